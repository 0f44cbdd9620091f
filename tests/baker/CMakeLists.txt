fas_add_test(test_baker
  SOURCES test_version.cpp
  LIBS fas::baker)
