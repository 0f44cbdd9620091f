fas_add_test(test_baker
  SOURCES test_version.cpp test_cut.cpp test_surfelize.cpp test_texture.cpp
  LIBS fas::baker)
target_sources(test_baker PRIVATE test_metrics.cpp test_render.cpp test_baselines.cpp test_plot.cpp test_evaluate.cpp)
