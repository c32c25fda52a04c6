glvl_add_library(camera SOURCES camera.cc frame_meta.cc HEADERS camera.h frame_meta.h PUBLIC_DEPS
                     glvl_util opencv_core PRIVATE_DEPS GDAL::GDAL opencv_calib3d)
