fas_add_test(test_baker
  SOURCES test_version.cpp test_cut.cpp test_surfelize.cpp test_texture.cpp test_knn.cpp test_normals.cpp test_radii.cpp
  LIBS fas::baker)
target_sources(test_baker PRIVATE test_metrics.cpp test_render.cpp test_baselines.cpp)
# Real-model surfelization checks read their input with the PLY reader.
target_link_libraries(test_baker PRIVATE fas::formats)
