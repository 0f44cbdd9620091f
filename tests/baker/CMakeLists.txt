fas_add_test(test_baker
  SOURCES test_version.cpp test_cut.cpp test_bake.cpp
  LIBS fas::baker)
