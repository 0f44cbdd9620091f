fas_add_test(test_runtime
  SOURCES test_hierarchy.cpp test_select.cpp
  LIBS fas::runtime)
