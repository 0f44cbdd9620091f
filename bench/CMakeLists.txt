# Benchmarks: each prints its figures next to a baseline measured in the same run.

add_executable(bench_ply bench_ply.cpp)
target_link_libraries(bench_ply PRIVATE fas::formats)
fas_set_warnings(bench_ply)

add_executable(bench_simplify bench_simplify.cpp)
target_link_libraries(bench_simplify PRIVATE fas::baker fas::formats meshoptimizer::meshoptimizer)
target_compile_definitions(bench_simplify PRIVATE FAS_DATA_DIR="${FAS_DATA_DIR}")
fas_set_warnings(bench_simplify)
