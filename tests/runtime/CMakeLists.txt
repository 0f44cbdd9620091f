fas_add_test(test_runtime
  SOURCES test_hierarchy.cpp test_select.cpp test_cut_index.cpp test_c_api.cpp test_c_api.c
  LIBS fas::runtime)
# Own executable: it replaces the global operator new/delete to count allocations.
fas_add_test(test_runtime_alloc
  SOURCES test_no_alloc.cpp
  LIBS fas::runtime)
# The budget test's reference repeats the selection's float formulas: no FMA contraction here
# either, as in the library.
target_compile_options(test_runtime PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off>)
