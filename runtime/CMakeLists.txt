# fas::runtime — the engine-side library: std + GLM only, C++17, no allocation per frame.
add_library(fas_runtime STATIC)
add_library(fas::runtime ALIAS fas_runtime)
target_sources(fas_runtime PRIVATE
  src/hierarchy.cpp
  src/select.cpp
  src/budget.cpp
  src/cut_avx2.cpp
  src/cut_avx512.cpp
  src/cut_index.cpp
  src/cut_index_avx2.cpp
  src/cut_index_avx512.cpp
  src/c_api.cpp
)
target_include_directories(fas_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fas_runtime PUBLIC glm::glm)
target_compile_features(fas_runtime PUBLIC cxx_std_17)
set_target_properties(fas_runtime PROPERTIES CXX_EXTENSIONS OFF EXPORT_NAME runtime)
fas_set_warnings(fas_runtime)
# The SIMD kernel and the scalar loop must make bit-identical decisions: no fused multiply-add
# in either (GCC contracts a * b + c by default when the target has FMA, e.g. -march=native).
target_compile_options(fas_runtime PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off>)

install(TARGETS fas_runtime EXPORT fasTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
