# fas::data — plain data types (InputModel, SurfelCloud, SurfelHierarchy, BakedAsset) shared by
# formats/ and the baker. Header-only, std only.
add_library(fas_data INTERFACE)
add_library(fas::data ALIAS fas_data)
target_include_directories(fas_data INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(fas_data INTERFACE cxx_std_17)
set_target_properties(fas_data PROPERTIES EXPORT_NAME data)

# fas::baker — the algorithms on plain arrays: surfelization, estimation, simplification,
# hierarchy, levels, metrics. No IO.
add_library(fas_baker STATIC)
add_library(fas::baker ALIAS fas_baker)
target_sources(fas_baker PRIVATE
  src/version.cpp
  src/cut.cpp
  src/knn.cpp
  src/normals.cpp
  src/radii.cpp
  src/surfelize.cpp
  src/texture.cpp
  src/metrics.cpp
  src/render.cpp
  src/baselines.cpp
  src/neighbors.cpp
  src/packed_neighbors.cpp
  src/reorder.cpp
  src/cost.cpp
  src/representative.cpp
  src/simplify.cpp
  src/bake.cpp
  src/plot.cpp
  src/evaluate.cpp
)
target_include_directories(fas_baker PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fas_baker
  PUBLIC fas::data fas::runtime
  PRIVATE glm::glm meshoptimizer::meshoptimizer)
target_compile_definitions(fas_baker PRIVATE FAS_VERSION="${PROJECT_VERSION}")
target_compile_features(fas_baker PUBLIC cxx_std_20)
set_target_properties(fas_baker PROPERTIES CXX_EXTENSIONS OFF EXPORT_NAME baker)
fas_set_warnings(fas_baker)

install(TARGETS fas_data fas_baker EXPORT fasTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
