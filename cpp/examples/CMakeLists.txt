# An example program built against the installed hexapilot package (CI builds it so):
#   cmake --install build/portable --prefix build/install
#   cmake -S cpp/examples -B build/examples -DCMAKE_PREFIX_PATH=$PWD/build/install
#   cmake --build build/examples && build/examples/motion_computer_example --seconds 3
cmake_minimum_required(VERSION 3.20)
project(hexapilot_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(hexapilot REQUIRED)
add_executable(motion_computer_example motion_computer.cpp)
target_link_libraries(motion_computer_example PRIVATE hexapilot::core)
