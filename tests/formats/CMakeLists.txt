fas_add_test(test_formats
  SOURCES test_io.cpp
  LIBS fas::formats)
