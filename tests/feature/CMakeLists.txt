glvl_add_test(feature SOURCES compact_descriptors_test.cc detector_test.cc matcher_test.cc
  DEPS glvl::feature glvl::testing)
