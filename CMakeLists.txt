cmake_minimum_required(VERSION 3.21)
project(fas VERSION 0.1.0 DESCRIPTION "Feature-adaptive surfel LOD baker" LANGUAGES C CXX)

option(FAS_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(FAS_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(FAS_BUILD_BENCH "Build the benchmarks in bench/" ${PROJECT_IS_TOP_LEVEL})
option(FAS_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(FAS_BUILD_CLI "Build the fas-bake command-line tool" ON)
option(FAS_WERROR "Treat warnings as errors" OFF)
set(FAS_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(FasWarnings)

include(deps/glm)
include(deps/meshoptimizer)
include(deps/tinygltf)
include(deps/tinyobjloader)
include(deps/openexr)

# Folder with the real public models, beside the checkout. Tests skip when it is absent.
set(FAS_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with the real test models")

add_subdirectory(runtime)
add_subdirectory(baker)
add_subdirectory(formats)
if(FAS_BUILD_CLI)
  add_subdirectory(baker/cli)
endif()
if(FAS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FAS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(FAS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FAS_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# find_package(fas) support for engine builds.
include(CMakePackageConfigHelpers)
install(EXPORT fasTargets NAMESPACE fas:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fas)
configure_package_config_file(cmake/fasConfig.cmake.in ${PROJECT_BINARY_DIR}/fasConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fas)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fasConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fasConfig.cmake ${PROJECT_BINARY_DIR}/fasConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fas)
