fas_add_test(test_formats
  SOURCES test_io.cpp test_asset_writer.cpp test_asset_reader.cpp
  LIBS fas::formats fas::baker TinyGLTF::TinyGLTF PkgConfig::STB)
