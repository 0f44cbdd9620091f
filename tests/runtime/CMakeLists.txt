fas_add_test(test_runtime
  SOURCES test_hierarchy.cpp
  LIBS fas::runtime)
