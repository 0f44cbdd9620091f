fas_add_test(test_formats
  SOURCES test_io.cpp test_ply.cpp test_ply_real.cpp test_gltf_reader.cpp test_obj.cpp
  LIBS fas::formats)
target_sources(test_formats PRIVATE test_exr.cpp)
target_link_libraries(test_formats PRIVATE PkgConfig::STB)
