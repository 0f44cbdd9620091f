// A per-frame query performs no heap allocation. Own executable: it replaces the global
// operator new/delete with counting versions, which would disturb other tests.
// The replaced operator new below uses malloc, so free in operator delete is right; GCC cannot
// see that through inlined std::allocator code and warns.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "fas/runtime/cut_index.h"
#include "fas/runtime/select.h"
#include "synthetic_hierarchy.h"

namespace {
std::atomic<size_t> g_allocations{0};
}

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(size ? size : 1);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("selection allocates nothing") {
  const auto h = fas::test::makeGridHierarchy(128, 96, 32, 2.f);
  const fas::rt::HierarchyView v = h.view();
  std::vector<uint32_t> nodes(fas::rt::selectCutBound(v)), parents(nodes.size());
  std::vector<float> morph(nodes.size());
  std::vector<uint8_t> scratch(fas::rt::selectScratchBound(v)), vscratch(fas::rt::validateScratchBound(v.node_count));
  std::vector<uint32_t> state_memory(fas::rt::cutStateBytes(v) / 4);
  fas::rt::CutState state;
  REQUIRE(fas::rt::initCutState(state, state_memory.data(), state_memory.size() * 4, v) == fas::rt::Status::Ok);
  float sphere[4];
  fas::rt::modelBoundingSphere(sphere, v);
  const float box[24] = {1, 0, 0, 0, -1, 0, 0, 100, 0, 1, 0, 0, 0, -1, 0, 80, 0, 0, 1, 10, 0, 0, -1, 10};
  std::vector<uint8_t> index_memory(fas::rt::cutIndexBytes(v));
  fas::rt::CutIndex index;

  SECTION("a frame of validation, cuts, indexed and coherent cuts and level choice makes no heap allocation") {
    const size_t before = g_allocations.load();
    REQUIRE(fas::rt::buildCutIndex(index, index_memory.data(), index_memory.size(), v) == fas::rt::Status::Ok);
    fas::rt::LevelSelector selector;
    uint32_t total = 0;
    for (int frame = 0; frame < 50; ++frame) {
      fas::rt::ViewParams p;
      p.camera_position[0] = 60.f + frame, p.camera_position[1] = 40.f, p.camera_position[2] = 80.f - frame;
      p.fov_y = 1.f, p.viewport_height = 1080.f;
      if (frame % 2) p.frustum_planes = box;
      if (frame % 5 == 0) p.surfel_budget = 2000;
      fas::rt::CutOutput out;
      out.nodes = nodes.data(), out.parents = parents.data(), out.morph = morph.data();
      out.capacity = uint32_t(nodes.size());
      REQUIRE(fas::rt::selectCut(out, v, p, scratch.data(), scratch.size()) == fas::rt::Status::Ok);
      total += out.count;
      REQUIRE(fas::rt::selectCutIndexed(out, v, index, p, scratch.data(), scratch.size()) == fas::rt::Status::Ok);
      total += out.count;
      fas::rt::CutOutput plain = out;  // nodes only: the AVX-512 indexed kernel, where present
      plain.parents = nullptr, plain.morph = nullptr;
      REQUIRE(fas::rt::selectCutIndexed(plain, v, index, p, scratch.data(), scratch.size()) == fas::rt::Status::Ok);
      total += plain.count;
      REQUIRE(fas::rt::selectCutCoherent(out, state, v, p, scratch.data(), scratch.size()) == fas::rt::Status::Ok);
      total += out.count;
      uint32_t level = 0;
      REQUIRE(fas::rt::selectLevel(&level, selector, v, p, sphere) == fas::rt::Status::Ok);
      REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == fas::rt::Status::Ok);
    }
    const size_t after = g_allocations.load();
    REQUIRE(total > 0);
    REQUIRE(after == before);
  }
  SECTION("the counter sees allocations (the check can fail)") {
    const size_t before = g_allocations.load();
    auto* p = new std::vector<int>(10);
    delete p;
    REQUIRE(g_allocations.load() > before);
  }
}
