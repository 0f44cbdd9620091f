# fas::formats — all file IO (PLY, PCD, glTF/GLB, OBJ, PNG, EXR). The only module that sees tinygltf,
# tinyobjloader or OpenEXR. Depends on the plain data types of fas::data and on fas::runtime
# (the hierarchy layout the asset embeds), never on the baker's algorithms.
add_library(fas_formats STATIC)
add_library(fas::formats ALIAS fas_formats)
target_sources(fas_formats PRIVATE
  src/io.cpp
  src/gltf_reader.cpp
  src/image.cpp
  src/model_reader.cpp
  src/ply_reader.cpp
  src/ply_writer.cpp
  src/pcd_reader.cpp
  src/obj_reader.cpp
  src/exr.cpp
  src/asset_writer.cpp
  src/asset_reader.cpp
  src/asset_ply.cpp
)
target_include_directories(fas_formats PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fas_formats
  PUBLIC fas::data fas::runtime
  PRIVATE TinyGLTF::TinyGLTF PkgConfig::STB tinyobjloader::tinyobjloader OpenEXR::OpenEXR meshoptimizer::meshoptimizer)
target_compile_features(fas_formats PUBLIC cxx_std_20)
set_target_properties(fas_formats PROPERTIES CXX_EXTENSIONS OFF EXPORT_NAME formats)
fas_set_warnings(fas_formats)

install(TARGETS fas_formats EXPORT fasTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
