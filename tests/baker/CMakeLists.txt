fas_add_test(test_baker
  SOURCES test_version.cpp test_cut.cpp
  LIBS fas::baker)
