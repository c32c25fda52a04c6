glvl_add_test(plugins
  SOURCES detector_conformance_test.cc keypoint_position_test.cc matching_test.cc orb_test.cc
    sift_test.cc
  DEPS glvl::sift glvl::orb glvl::testing)
