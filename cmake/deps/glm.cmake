if(TARGET glm::glm)
  return()
endif()
find_package(glm REQUIRED)
