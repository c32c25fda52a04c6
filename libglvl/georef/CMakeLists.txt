glvl_add_library(georef
  SOURCES crs.cc geo_map.cc geo_transform.cc geodesy.cc raster_writer.cc tiling.cc
  HEADERS crs.h geo_map.h geo_transform.h geodesy.h raster_writer.h tiling.h
  PUBLIC_DEPS glvl_util opencv_core
  PRIVATE_DEPS GDAL::GDAL glvl_GeographicLib opencv_imgproc)
