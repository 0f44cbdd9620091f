if(TARGET TinyGLTF::TinyGLTF)
  return()
endif()
# Debian ships tinygltf as a shared library; its header includes stb_image.h from the stb module.
find_package(TinyGLTF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
