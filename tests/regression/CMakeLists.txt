# Replays every input of tests/regression/ (hostile hand-made files and every crash or hang the
# fuzzers found) through its reader and checks the outcome listed in expected.txt.
fas_add_test(test_regression
  SOURCES test_regression.cpp
  LIBS fas::formats fas::runtime)
