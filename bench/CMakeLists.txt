# Benchmarks: each prints its figures next to a baseline measured in the same run.

add_executable(bench_ply bench_ply.cpp)
target_link_libraries(bench_ply PRIVATE fas::formats)
fas_set_warnings(bench_ply)

add_executable(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE fas::runtime fas::formats fas::baker glm::glm)
target_include_directories(bench_runtime PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_runtime PRIVATE FAS_DATA_DIR="${FAS_DATA_DIR}")
target_compile_features(bench_runtime PRIVATE cxx_std_20)
fas_set_warnings(bench_runtime)

add_executable(bench_simplify bench_simplify.cpp)
target_link_libraries(bench_simplify PRIVATE fas::baker fas::formats meshoptimizer::meshoptimizer)
target_compile_definitions(bench_simplify PRIVATE FAS_DATA_DIR="${FAS_DATA_DIR}")
fas_set_warnings(bench_simplify)

# bench_scale: whole bakes of generated point sets of growing size (time per stage, heap per point).
add_executable(bench_scale bench_scale.cpp)
target_link_libraries(bench_scale PRIVATE fas::baker meshoptimizer::meshoptimizer)
target_compile_features(bench_scale PRIVATE cxx_std_20)
fas_set_warnings(bench_scale)

# bench_quality: the paper's quality claims on the real models (scripts/quality.sh -> docs/quality.md).
add_executable(bench_quality quality/quality_main.cpp)
target_link_libraries(bench_quality PRIVATE fas::baker fas::formats)
target_compile_features(bench_quality PRIVATE cxx_std_20)
fas_set_warnings(bench_quality)
