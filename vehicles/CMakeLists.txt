canopy_add_library(vehicles
  SOURCES
    quadrotor_model.cc
    quadrotor.cc
    se3_controller.cc
    flatness.cc
    depth_camera.cc
    network.cc
  DEPS canopy::physics canopy::world_gen canopy::common Eigen3::Eigen)
