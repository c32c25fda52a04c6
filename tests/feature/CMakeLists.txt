glvl_add_test(feature SOURCES detector_test.cc matcher_test.cc DEPS glvl::feature glvl::testing)
