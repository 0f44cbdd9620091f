fas_add_test(test_formats
  SOURCES test_io.cpp test_ply.cpp test_ply_real.cpp test_gltf_reader.cpp test_obj.cpp test_model_reader.cpp test_image.cpp
  LIBS fas::formats fas::baker TinyGLTF::TinyGLTF)
# The baked asset.
target_sources(test_formats PRIVATE test_asset_writer.cpp test_asset_reader.cpp)
target_sources(test_formats PRIVATE test_exr.cpp)
target_link_libraries(test_formats PRIVATE PkgConfig::STB)

# libFuzzer target for the PLY reader: configure with clang, -DFAS_BUILD_FUZZERS=ON and
# -DFAS_SANITIZE=address,undefined,fuzzer-no-link; run build/tests/formats/fuzz_ply <corpus dir>.
if(FAS_BUILD_FUZZERS)
  add_executable(fuzz_ply fuzz_ply.cpp)
  target_link_libraries(fuzz_ply PRIVATE fas::formats)
  target_compile_options(fuzz_ply PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_ply PRIVATE -fsanitize=fuzzer)
  fas_set_warnings(fuzz_ply)
endif()
