if(TARGET meshoptimizer::meshoptimizer)
  return()
endif()
find_package(meshoptimizer REQUIRED)  # Debian: 0.18; use no newer API
