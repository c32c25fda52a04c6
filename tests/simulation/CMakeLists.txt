glvl_add_test(simulation
  SOURCES camera_pose_test.cc image_formation_test.cc simulation_options_test.cc simulator_test.cc
  DEPS glvl::simulation opencv_imgcodecs opencv_imgproc)
