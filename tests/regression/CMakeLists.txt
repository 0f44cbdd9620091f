# Replays every input of tests/regression/ (hostile hand-made files and every crash or hang the
# fuzzers found) through its reader and checks the outcome listed in expected.txt.
fas_add_test(test_regression
  SOURCES test_regression.cpp ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_hierarchy.cpp
  LIBS fas::formats fas::runtime)
set_source_files_properties(${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_hierarchy.cpp PROPERTIES
  COMPILE_DEFINITIONS FAS_FUZZ_REPLAY)

# fas-bake on every hostile input of expected.txt that a reader refuses: exit code 2, one line
# "fas-bake: <file>: <problem>" on stderr, no output file (cli_hostile.cmake). Plus one usage
# error (exit 1) and one output error (exit 3).
if(TARGET fas-bake)
  # Re-run CMake when the list changes, so that a new file gets its test without a fresh build.
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS expected.txt)
  file(STRINGS expected.txt lines REGEX "^[^# ]+ +(ply|pcd|gltf|obj) +error: ")
  foreach(line IN LISTS lines)
    string(REGEX MATCH "^[^ ]+" file "${line}")
    add_test(NAME "cli hostile: ${file}"
      COMMAND ${CMAKE_COMMAND} -DFAS_BAKE=$<TARGET_FILE:fas-bake> -DEXPECT_CODE=2
        -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/${file}
        -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/cli_hostile/${file}/out.glb
        -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile.cmake)
  endforeach()
  add_test(NAME "cli hostile: no arguments is a usage error"
    COMMAND ${CMAKE_COMMAND} -DFAS_BAKE=$<TARGET_FILE:fas-bake> -DEXPECT_CODE=1 -DINPUT= "-DPREFIX=fas-bake: "
      -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/cli_hostile/usage/out.glb
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile.cmake)
  add_test(NAME "cli hostile: an output folder that does not exist is an output error"
    COMMAND ${CMAKE_COMMAND} -DFAS_BAKE=$<TARGET_FILE:fas-bake> -DEXPECT_CODE=3
      -DINPUT=${PROJECT_SOURCE_DIR}/tests/fuzz/seeds/ply/tri_ascii.ply
      -DOUTPUT=/nonexistent-fas-dir/out.glb "-DPREFIX=fas-bake: /nonexistent-fas-dir"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile.cmake)
endif()
