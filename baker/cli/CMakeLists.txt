# fas-bake and fas-eval command-line tools (argv -> BakeConfig -> formats + baker).

# fas-eval: metrics, renders and report of a baked asset against its original (docs/metrics.md).
add_executable(fas-eval eval_main.cpp)
target_link_libraries(fas-eval PRIVATE fas::baker fas::formats)
target_compile_features(fas-eval PRIVATE cxx_std_20)
fas_set_warnings(fas-eval)
install(TARGETS fas-eval)
