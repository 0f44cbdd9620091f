fas_add_test(test_runtime
  SOURCES test_hierarchy.cpp test_select.cpp test_c_api.cpp test_c_api.c
  LIBS fas::runtime)
# Own executable: it replaces the global operator new/delete to count allocations.
fas_add_test(test_runtime_alloc
  SOURCES test_no_alloc.cpp
  LIBS fas::runtime)
