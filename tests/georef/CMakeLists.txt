glvl_add_test(georef
  SOURCES geo_map_test.cc geodesy_test.cc geo_transform_test.cc tiling_test.cc
  DEPS glvl::georef glvl::testing GDAL::GDAL opencv_imgcodecs opencv_imgproc)
