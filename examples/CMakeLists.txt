# Examples: each a small program against the public API.

# engine_integration: load-time validation and per-frame level + cut selection (runtime only).
add_executable(engine_integration engine_integration/main.cpp)
# fas::formats only for reading a baked file (--asset); the per-frame path is fas::runtime alone.
target_link_libraries(engine_integration PRIVATE fas::runtime fas::formats)
target_include_directories(engine_integration PRIVATE ${PROJECT_SOURCE_DIR}/tests)
fas_set_warnings(engine_integration)

# splat_viewer: CPU splat renderer over the continuous cut with morphing, PNG frames.
add_executable(splat_viewer splat_viewer/main.cpp)
target_link_libraries(splat_viewer PRIVATE fas::runtime fas::formats glm::glm)
target_include_directories(splat_viewer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
fas_set_warnings(splat_viewer)

if(FAS_BUILD_TESTS)
  add_test(NAME "example: engine_integration" COMMAND engine_integration --leaves 65536 --frames 10)
  add_test(NAME "example: engine_integration with a budget"
           COMMAND engine_integration --leaves 65536 --frames 10 --budget 3000)
  # The budget must bind on the near frames; a frame over it, or any error, fails the test
  # (PASS_REGULAR_EXPRESSION alone would ignore the exit code).
  set_tests_properties("example: engine_integration with a budget" PROPERTIES
                       PASS_REGULAR_EXPRESSION "\\(budget\\)" FAIL_REGULAR_EXPRESSION "over the budget|frame [0-9]+: ")
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/splat_frames)
  add_test(NAME "example: splat_viewer frames" COMMAND splat_viewer --check --out ${CMAKE_CURRENT_BINARY_DIR}/splat_frames)
endif()
