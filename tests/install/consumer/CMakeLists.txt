# A minimal engine-side project: fas comes from an installed prefix only.
cmake_minimum_required(VERSION 3.20)
project(fas_consumer CXX)
find_package(fas REQUIRED)
add_executable(consumer main.cpp)
target_compile_features(consumer PRIVATE cxx_std_20)
target_link_libraries(consumer PRIVATE fas::baker fas::formats fas::runtime)
