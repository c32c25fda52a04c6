glvl_add_test(retrieval SOURCES descriptor_reduction_test.cc feature_cells_test.cc
  index_geometry_test.cc patch_index_build_test.cc patch_index_test.cc
  vlad_test.cc
  DEPS glvl::retrieval glvl::testing glvl::plugins opencv_imgproc opencv_imgcodecs)
