# fas::runtime — the engine-side library: std + GLM only, C++17, no allocation per frame.
add_library(fas_runtime STATIC)
add_library(fas::runtime ALIAS fas_runtime)
target_sources(fas_runtime PRIVATE
  src/hierarchy.cpp
  src/select.cpp
  src/c_api.cpp
)
target_include_directories(fas_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fas_runtime PUBLIC glm::glm)
target_compile_features(fas_runtime PUBLIC cxx_std_17)
set_target_properties(fas_runtime PROPERTIES CXX_EXTENSIONS OFF EXPORT_NAME runtime)
fas_set_warnings(fas_runtime)

install(TARGETS fas_runtime EXPORT fasTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
