glvl_add_library(util
  SOURCES config.cc csv.cc progress.cc strings.cc
  HEADERS check.h config.h csv.h progress.h registry.h strings.h timer.h
  PUBLIC_DEPS GDAL::GDAL
  PRIVATE_DEPS yaml-cpp)
