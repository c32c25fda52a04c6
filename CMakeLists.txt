cmake_minimum_required(VERSION 3.18)
project(glvl VERSION 0.1.0 DESCRIPTION "Global-local visual localization of UAVs on geo-referenced maps"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # static layers also link into the Python module
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GLVL_BUILD_TESTS "Build the Catch2 tests" ON)
option(GLVL_BUILD_APPS "Build the command-line tools" ON)
# The Python module (bindings/python) is built by default when Python's headers and pybind11 are
# found; pass -DPython_EXECUTABLE=... to pick the interpreter (the Makefile uses Debian's).
find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 QUIET CONFIG)
if(Python_FOUND AND pybind11_FOUND)
  set(GLVL_PYTHON_DEFAULT ON)
else()
  set(GLVL_PYTHON_DEFAULT OFF)
endif()
option(GLVL_BUILD_PYTHON "Build the pybind11 module and its Python package" ${GLVL_PYTHON_DEFAULT})

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(glvlDependencies)  # find_package() of every dependency; shared with glvlConfig.cmake

add_compile_options(-Wall -Wextra)

include(glvlTargets)       # glvl_add_library(): one target per layer and plugin
add_subdirectory(libglvl)
add_subdirectory(plugins)

# The umbrella target: everything a user of the library links.
add_library(glvl INTERFACE)
add_library(glvl::glvl ALIAS glvl)
target_link_libraries(glvl INTERFACE ${GLVL_LIBRARIES})
install(TARGETS glvl EXPORT glvlTargets)

if(GLVL_BUILD_APPS)
  add_subdirectory(apps)
  # The benchmark driver (bench/README.md): built with the tools, run by `make bench`, never a test.
  option(GLVL_BUILD_BENCH "Build the benchmark driver glvl-bench" ON)
  if(GLVL_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()
if(GLVL_BUILD_PYTHON)
  add_subdirectory(bindings/python)
endif()
# The libFuzzer targets of the loaders (tests/fuzz, `make fuzz`): a clang build with
# -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS, without the tests (which replay the same targets'
# corpora without libFuzzer).
option(GLVL_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
if(GLVL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GLVL_BUILD_FUZZERS needs clang (libFuzzer); `make fuzz` sets it up")
  endif()
  if(GLVL_BUILD_TESTS)
    message(FATAL_ERROR "GLVL_BUILD_FUZZERS: configure with -DGLVL_BUILD_TESTS=OFF")
  endif()
  add_subdirectory(tests/fuzz)
endif()
if(GLVL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(GLVL_BUILD_PYTHON)
    add_subdirectory(tests/python)  # pytest, and pip install . into a fresh virtual environment
  endif()
endif()

# find_package(glvl) support.
include(CMakePackageConfigHelpers)
set(GLVL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/glvl")
install(EXPORT glvlTargets NAMESPACE glvl:: DESTINATION "${GLVL_CMAKE_DIR}")
configure_package_config_file(cmake/glvlConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/glvlConfig.cmake"
                              INSTALL_DESTINATION "${GLVL_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/glvlConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/glvlConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/glvlConfigVersion.cmake"
              cmake/glvlDependencies.cmake
        DESTINATION "${GLVL_CMAKE_DIR}")
