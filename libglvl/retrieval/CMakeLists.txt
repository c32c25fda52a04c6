glvl_add_library(retrieval
  SOURCES descriptor_reduction.cc feature_cells.cc global_descriptor.cc index_geometry.cc
    patch_descriptors.cc patch_index.cc vlad.cc
  HEADERS descriptor_reduction.h feature_cells.h global_descriptor.h index_geometry.h
    patch_descriptors.h patch_index.h vlad.h
  PUBLIC_DEPS glvl_feature glvl_georef glvl_util opencv_core
  PRIVATE_DEPS opencv_imgproc LAPACK::LAPACK)
