canopy_add_test(vehicles_test
  SOURCES quadrotor_model_test.cc quadrotor_test.cc se3_controller_test.cc depth_camera_test.cc
          flatness_test.cc
  DEPS canopy::vehicles canopy::physics canopy::world_gen canopy::common)
canopy_add_test(network_test SOURCES network_test.cc DEPS canopy::vehicles)
