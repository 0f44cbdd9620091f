# fas-bake and fas-eval command-line tools (argv -> BakeConfig -> formats + baker).

# fas-eval: metrics, renders and report of a baked asset against its original (docs/metrics.md).
add_executable(fas-eval eval_main.cpp huge_pages.cpp)
target_link_libraries(fas-eval PRIVATE fas::baker fas::formats)
target_compile_features(fas-eval PRIVATE cxx_std_20)
fas_set_warnings(fas-eval)
install(TARGETS fas-eval)

# The fas-bake argument parser, progress lines and report formatting (no file IO), shared by
# fas-bake, its tests and the fuzz_args fuzzer.
add_library(fas_bake_cli STATIC args.cpp progress.cpp report.cpp)
target_include_directories(fas_bake_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fas_bake_cli PUBLIC fas::baker fas::formats)
target_compile_features(fas_bake_cli PUBLIC cxx_std_20)
fas_set_warnings(fas_bake_cli)

# fas-bake: model -> baked multi-level glTF point asset (docs/cli.md).
add_executable(fas-bake main.cpp huge_pages.cpp)
target_link_libraries(fas-bake PRIVATE fas_bake_cli)
fas_set_warnings(fas-bake)
install(TARGETS fas-bake)
