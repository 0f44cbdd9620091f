if(TARGET OpenEXR::OpenEXR)
  return()
endif()
find_package(OpenEXR REQUIRED)
