fas_add_test(test_formats
  SOURCES test_io.cpp test_ply.cpp test_ply_real.cpp test_pcd.cpp test_gltf_reader.cpp test_obj.cpp test_model_reader.cpp test_image.cpp
  LIBS fas::formats fas::baker TinyGLTF::TinyGLTF)
# The baked asset.
target_sources(test_formats PRIVATE test_asset_writer.cpp test_asset_reader.cpp)
target_sources(test_formats PRIVATE test_exr.cpp)
target_link_libraries(test_formats PRIVATE PkgConfig::STB)

