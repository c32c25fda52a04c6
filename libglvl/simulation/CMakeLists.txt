glvl_add_library(simulation
  SOURCES camera_pose.cc flight_path.cc frame_renderer.cc image_effects.cc map_degradation.cc
          scene_change.cc simulation_options.cc simulator.cc
  HEADERS camera_pose.h flight_path.h frame_renderer.h image_effects.h map_degradation.h
          scene_change.h simulation_options.h simulator.h
  PUBLIC_DEPS glvl_georef glvl_camera opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_calib3d)
