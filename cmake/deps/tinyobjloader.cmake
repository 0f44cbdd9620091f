if(TARGET tinyobjloader::tinyobjloader)
  return()
endif()
find_package(tinyobjloader REQUIRED)
