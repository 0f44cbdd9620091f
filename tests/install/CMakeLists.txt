# An engine build that uses fas only through `cmake --install` and find_package(fas): installs
# this build into a private prefix, configures and builds consumer/ against it, and runs it.
# Not in sanitizer builds: their libraries need the sanitizer runtime the consumer does not link.
if(FAS_SANITIZE)
  return()
endif()
add_test(NAME "install: an engine build finds fas with find_package"
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install_check
          -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer "-DGENERATOR=${CMAKE_GENERATOR}"
          -DCXX=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties("install: an engine build finds fas with find_package" PROPERTIES TIMEOUT 300)
