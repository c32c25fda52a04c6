# A project that uses an installed glvl, as a user's would.
cmake_minimum_required(VERSION 3.18)
project(glvl_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(glvl REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE glvl::glvl)
