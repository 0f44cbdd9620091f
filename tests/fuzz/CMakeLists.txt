# libFuzzer targets (FAS_BUILD_FUZZERS=ON, clang only). scripts/fuzz.sh configures a separate
# build folder with clang, builds these and runs them; docs/reliability.md has the results.
#
# The fas libraries of this configuration are instrumented for coverage (fuzzer-no-link) and
# built with AddressSanitizer + UBSan; each target links them with the fuzzer runtime.
# tinygltf and tinyobjloader are prebuilt system libraries: not instrumented, so libFuzzer sees
# no coverage inside them, but a crash inside them still stops the run.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FAS_BUILD_FUZZERS needs clang (configure with CC=clang CXX=clang++)")
endif()

set(FAS_FUZZ_SANITIZERS "address,undefined" CACHE STRING "Sanitizers of the fuzz build")
set(_fas_fuzz_flags -fsanitize=${FAS_FUZZ_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

foreach(lib fas_runtime fas_formats fas_baker fas_bake_cli)
  if(TARGET ${lib})
    target_compile_options(${lib} PRIVATE ${_fas_fuzz_flags} -fsanitize=fuzzer-no-link)
  endif()
endforeach()

# fas_add_fuzzer(name SOURCES ... LIBS ...): executable <name> (CMake target fas_<name>, so it
# cannot clash with a fuzz target another directory defines).
function(fas_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fas_${name} ${F_SOURCES})
  set_target_properties(fas_${name} PROPERTIES OUTPUT_NAME ${name})
  target_link_libraries(fas_${name} PRIVATE ${F_LIBS})
  target_compile_options(fas_${name} PRIVATE ${_fas_fuzz_flags} -fsanitize=fuzzer)
  target_link_options(fas_${name} PRIVATE -fsanitize=fuzzer,${FAS_FUZZ_SANITIZERS})
  target_compile_features(fas_${name} PRIVATE cxx_std_20)
  fas_set_warnings(fas_${name})
  set_property(GLOBAL APPEND PROPERTY FAS_FUZZERS fas_${name})
endfunction()

fas_add_fuzzer(fuzz_ply SOURCES fuzz_ply.cpp LIBS fas::formats)
fas_add_fuzzer(fuzz_pcd SOURCES fuzz_pcd.cpp LIBS fas::formats)
fas_add_fuzzer(fuzz_gltf SOURCES fuzz_gltf.cpp LIBS fas::formats)
fas_add_fuzzer(fuzz_obj SOURCES fuzz_obj.cpp LIBS fas::formats)
fas_add_fuzzer(fuzz_hierarchy SOURCES fuzz_hierarchy.cpp LIBS fas::runtime fas::data)
fas_add_fuzzer(fuzz_asset SOURCES fuzz_asset.cpp LIBS fas::formats fas::runtime)

# The fas-bake argument parser, when the CLI is part of this build (baker/cli, FAS_BUILD_CLI).
if(TARGET fas_bake_cli)
  fas_add_fuzzer(fuzz_args SOURCES fuzz_args.cpp LIBS fas_bake_cli fas::baker)
endif()

# Seeds for fuzz_asset, written by the asset writer (scripts/fuzz.sh runs it).
add_executable(fas_fuzz_asset_seeds fuzz_asset_seeds.cpp)
set_target_properties(fas_fuzz_asset_seeds PROPERTIES OUTPUT_NAME fuzz_asset_seeds)
target_link_libraries(fas_fuzz_asset_seeds PRIVATE fas::formats)
target_compile_options(fas_fuzz_asset_seeds PRIVATE ${_fas_fuzz_flags})
target_link_options(fas_fuzz_asset_seeds PRIVATE -fsanitize=${FAS_FUZZ_SANITIZERS})
fas_set_warnings(fas_fuzz_asset_seeds)
set_property(GLOBAL APPEND PROPERTY FAS_FUZZERS fas_fuzz_asset_seeds)

get_property(_fas_fuzzers GLOBAL PROPERTY FAS_FUZZERS)
add_custom_target(fas_fuzzers DEPENDS ${_fas_fuzzers})
