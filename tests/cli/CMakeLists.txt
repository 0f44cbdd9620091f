# CLI end-to-end tests (fas-bake on real and hostile inputs).

# fas-eval end to end: a baked synthetic torus, JSON + report checked (eval_check.cmake).
if(TARGET fas-eval)
  add_executable(eval_fixture eval_fixture.cpp)
  target_link_libraries(eval_fixture PRIVATE fas_test_common fas::baker fas::formats)
  target_compile_features(eval_fixture PRIVATE cxx_std_20)
  fas_set_warnings(eval_fixture)
  add_test(NAME "cli: fas-eval end to end"
           COMMAND ${CMAKE_COMMAND} -DFAS_EVAL=$<TARGET_FILE:fas-eval> -DFIXTURE=$<TARGET_FILE:eval_fixture>
                   -DDIR=${CMAKE_CURRENT_BINARY_DIR}/eval_e2e -P ${CMAKE_CURRENT_SOURCE_DIR}/eval_check.cmake)
endif()

# fas-bake end to end (test_cli.cpp) and its argument parser (test_args.cpp).
if(TARGET fas-bake)
  fas_add_test(test_cli
    SOURCES test_cli.cpp test_args.cpp
    LIBS fas::formats fas_bake_cli TinyGLTF::TinyGLTF PkgConfig::STB)
  target_compile_definitions(test_cli PRIVATE FAS_BAKE_PATH="$<TARGET_FILE:fas-bake>")
  add_dependencies(test_cli fas-bake)
endif()

# The baked assets in the tools engines use (Khronos glTF-Validator, glTF-Transform, three.js):
# needs node and tests/js/node_modules (installed by scripts/install-deps.sh); skipped without them.
find_program(FAS_NODE node)
if(TARGET fas-bake AND FAS_NODE AND EXISTS ${PROJECT_SOURCE_DIR}/tests/js/node_modules)
  add_test(NAME "js: fas-bake assets in glTF-Validator, glTF-Transform and three.js"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/js/run.sh $<TARGET_FILE:fas-bake> ${FAS_DATA_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/js_assets)
  set_tests_properties("js: fas-bake assets in glTF-Validator, glTF-Transform and three.js"
    PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
