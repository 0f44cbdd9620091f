# Benchmarks: each prints its figures next to a baseline measured in the same run.

add_executable(bench_ply bench_ply.cpp)
target_link_libraries(bench_ply PRIVATE fas::formats)
fas_set_warnings(bench_ply)
