find_package(Catch2 2 REQUIRED)
include(Catch)

# One precompiled Catch2 main shared by every test executable (it is the slowest file to build).
add_library(fas_test_main OBJECT common/catch_main.cpp)
target_link_libraries(fas_test_main PUBLIC Catch2::Catch2)
target_compile_features(fas_test_main PUBLIC cxx_std_20)

add_library(fas_test_common INTERFACE)
target_include_directories(fas_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(fas_test_common INTERFACE
  FAS_DATA_DIR="${FAS_DATA_DIR}"
  FAS_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# fas_add_test(name SOURCES a.cpp b.cpp LIBS fas::baker ...): one Catch2 executable, every
# TEST_CASE registered with CTest as "<name>: <test case>".
function(fas_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE fas_test_main fas_test_common ${T_LIBS})
  fas_set_warnings(${name})
  catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 900)
endfunction()

add_subdirectory(runtime)
add_subdirectory(formats)
add_subdirectory(baker)
add_subdirectory(cli)
add_subdirectory(regression)
add_subdirectory(install)
