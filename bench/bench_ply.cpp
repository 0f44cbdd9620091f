// bench_ply: binary little-endian surfel PLY parse throughput.
//
// Builds an in-memory PLY of 2,000,000 surfels in the common surfel layout (float x y z nx ny nz
// radius, uchar red green blue: 31 bytes a record, about 62 MB), parses it several times with
// readPlyFromMemory and prints the median MB/s next to two baselines measured in the same run on
// the same bytes: a plain memcpy (the memory-bandwidth ceiling) and a naive reader that decodes
// one property at a time through a per-value type switch. Target: >= 500 MB/s.
//
// Wall time and this thread's CPU time are both measured: on a shared, overloaded machine the
// wall figure mostly measures the scheduler, the CPU-time figure the parser. The load average
// is printed so the two can be judged.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <stdlib.h>  // getloadavg

#include "fas/data/color.h"
#include "fas/formats/ply.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

double threadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Wall and CPU seconds of one call.
struct Timing {
  double wall, cpu;
};
template <class F>
Timing timeIt(F&& f) {
  const double c0 = threadCpuSeconds();
  const auto t0 = Clock::now();
  f();
  const auto t1 = Clock::now();
  return {seconds(t0, t1), threadCpuSeconds() - c0};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

uint64_t splitmix(uint64_t& s) {
  uint64_t z = (s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// The baseline a first attempt would write: per record, per property, a switch on the type name
// resolved at header time, each value converted on its own.
enum class T { kFloat, kUchar };
struct NaiveProp {
  T type;
  float* dst;
  int stride;
  bool color;
};
size_t naiveParse(const uint8_t* data, size_t size, size_t header_bytes, size_t n, std::vector<float>& pos,
                  std::vector<float>& nrm, std::vector<float>& rad, std::vector<float>& col) {
  pos.assign(3 * n, 0.f);
  nrm.assign(3 * n, 0.f);
  rad.assign(n, 0.f);
  col.assign(3 * n, 0.f);
  const uint8_t* p = data + header_bytes;
  const uint8_t* end = data + size;
  for (size_t i = 0; i < n; ++i) {
    const NaiveProp props[10] = {{T::kFloat, &pos[3 * i], 0, false},     {T::kFloat, &pos[3 * i + 1], 0, false},
                                 {T::kFloat, &pos[3 * i + 2], 0, false}, {T::kFloat, &nrm[3 * i], 0, false},
                                 {T::kFloat, &nrm[3 * i + 1], 0, false}, {T::kFloat, &nrm[3 * i + 2], 0, false},
                                 {T::kFloat, &rad[i], 0, false},         {T::kUchar, &col[3 * i], 0, true},
                                 {T::kUchar, &col[3 * i + 1], 0, true},  {T::kUchar, &col[3 * i + 2], 0, true}};
    for (const NaiveProp& q : props) {
      switch (q.type) {
        case T::kFloat:
          if (end - p < 4) return i;
          std::memcpy(q.dst, p, 4);
          p += 4;
          break;
        case T::kUchar:
          if (end - p < 1) return i;
          *q.dst = fas::srgbByteToLinear(*p);
          p += 1;
          break;
      }
    }
  }
  return n;
}

}  // namespace

int main() {
  const size_t n = 2000000;
  fas::SurfelCloud cloud;
  cloud.resize(n);
  uint64_t seed = 42;
  auto uni = [&] { return float(splitmix(seed) >> 40) * (1.f / 16777216.f); };
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) cloud.positions[3 * i + size_t(c)] = uni() * 10.f;
    const float z = 2.f * uni() - 1.f, phi = 6.2831853f * uni(), r = std::sqrt(1.f - z * z);
    cloud.normals[3 * i] = r * std::cos(phi);
    cloud.normals[3 * i + 1] = r * std::sin(phi);
    cloud.normals[3 * i + 2] = z;
    cloud.radii[i] = 0.001f + 0.01f * uni();
    for (int c = 0; c < 3; ++c) cloud.colors[3 * i + size_t(c)] = uni();
  }
  std::vector<uint8_t> bytes;
  fas::writePlyToMemory(cloud, bytes);
  const size_t header_bytes = bytes.size() - 31 * n;
  const double mb = double(bytes.size()) / 1e6;
  std::printf("bench_ply: %zu surfels, %.1f MB binary little-endian (31 bytes/record)\n", n, mb);

  const int runs = 9;
  std::vector<double> parse_t, memcpy_t, naive_t, parse_c, memcpy_c, naive_c, ratio_t;
  std::vector<uint8_t> copy(bytes.size());
  fas::InputModel model;
  size_t peak_bytes = 0;
  for (int r = 0; r < runs; ++r) {
    const Timing tm = timeIt([&] { std::memcpy(copy.data(), bytes.data(), bytes.size()); });
    if (copy[size_t(r) * 1000] != bytes[size_t(r) * 1000]) return 3;  // keep the copy observable

    fas::ReadReport report;
    std::string error;
    bool ok = false;
    const Timing tp =
        timeIt([&] { ok = fas::readPlyFromMemory(bytes.data(), bytes.size(), "bench.ply", model, report, error); });
    if (!ok || model.vertexCount() != n) {
      std::fprintf(stderr, "parse failed: %s\n", error.c_str());
      return 2;
    }
    peak_bytes = std::max(peak_bytes, 4 * (model.positions.capacity() + model.normals.capacity() +
                                           model.colors.capacity() + model.radii.capacity() +
                                           model.uvs.capacity()) +
                                          4 * model.triangles.capacity());

    std::vector<float> p, nn, rr, cc;
    size_t got = 0;
    const Timing tn = timeIt([&] { got = naiveParse(bytes.data(), bytes.size(), header_bytes, n, p, nn, rr, cc); });
    if (got != n || p[3 * 12345] != model.positions[3 * 12345] || cc[77] != model.colors[77]) return 4;
    memcpy_t.push_back(tm.wall);
    memcpy_c.push_back(tm.cpu);
    parse_t.push_back(tp.wall);
    parse_c.push_back(tp.cpu);
    naive_t.push_back(tn.wall);
    naive_c.push_back(tn.cpu);
    ratio_t.push_back(tm.wall / tp.wall);
  }
  // The reader must have decoded exactly what was written.
  if (std::memcmp(model.positions.data(), cloud.positions.data(), 4 * 3 * n) != 0 ||
      std::memcmp(model.radii.data(), cloud.radii.data(), 4 * n) != 0) {
    std::fprintf(stderr, "round trip mismatch\n");
    return 5;
  }
  double load[1] = {-1.0};
  getloadavg(load, 1);
  const double parse_mbs = mb / median(parse_t), parse_cpu = mb / median(parse_c);
  const double memcpy_mbs = mb / median(memcpy_t), memcpy_cpu = mb / median(memcpy_c);
  const double naive_mbs = mb / median(naive_t), naive_cpu = mb / median(naive_c);
  std::printf("load average %.1f; medians of %d runs\n", load[0], runs);
  std::printf("parse: %.0f MB/s, memcpy: %.0f MB/s, ratio %.3f (wall; median of per-run ratios %.3f)\n", parse_mbs,
              memcpy_mbs, parse_mbs / memcpy_mbs, median(ratio_t));
  std::printf("parse: %.0f MB/s, memcpy: %.0f MB/s, ratio %.3f (thread CPU time)\n", parse_cpu, memcpy_cpu,
              parse_cpu / memcpy_cpu);
  std::printf("naive per-property reader: %.0f MB/s wall, %.0f MB/s CPU; parse/naive %.2f (wall), %.2f (CPU)\n",
              naive_mbs, naive_cpu, parse_mbs / naive_mbs, parse_cpu / naive_cpu);
  std::printf("target >= 500 MB/s: %s (wall), %s (CPU time)\n", parse_mbs >= 500.0 ? "met" : "NOT met",
              parse_cpu >= 500.0 ? "met" : "NOT met");
  std::printf("InputModel: %.1f bytes/surfel (input file %.1f bytes/surfel)\n", double(peak_bytes) / double(n),
              double(bytes.size()) / double(n));
  return 0;
}
