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
