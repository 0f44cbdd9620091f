fas_add_test(test_baker
  SOURCES test_version.cpp test_cut.cpp
  LIBS fas::baker)
# The baked asset.
target_sources(test_baker PRIVATE test_bake.cpp)
# Surfelization and estimation.
target_sources(test_baker PRIVATE test_surfelize.cpp test_texture.cpp test_knn.cpp test_normals.cpp test_radii.cpp)
# The simplifier and its hierarchy.
target_sources(test_baker PRIVATE test_neighbors.cpp test_packed_neighbors.cpp test_reorder.cpp test_cost.cpp test_representative.cpp
                                  test_simplify.cpp test_hierarchy_invariants.cpp test_sort_ids.cpp)
# test_sort_ids checks a helper internal to the baker.
target_include_directories(test_baker PRIVATE ${PROJECT_SOURCE_DIR}/baker/src)
# Quality metrics, renderer, baselines.
target_sources(test_baker PRIVATE test_metrics.cpp test_render.cpp test_baselines.cpp test_plot.cpp test_evaluate.cpp)
# Real-model checks read their input with the PLY reader.
target_link_libraries(test_baker PRIVATE fas::formats)
