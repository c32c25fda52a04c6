find_package(CLI11 2 REQUIRED CONFIG)

# Code shared by the command-line tools (map options, output helpers); not part of the library.
add_library(glvl_app_common STATIC common/allocator.cc common/map_args.cc)
target_include_directories(glvl_app_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glvl_app_common PUBLIC glvl glvl_plugins CLI11::CLI11 PRIVATE GDAL::GDAL)  # GDAL_CACHEMAX

add_subdirectory(localize)
add_subdirectory(simulate)
