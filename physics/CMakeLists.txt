# The only library that sees Bullet (double-precision build, linked privately).
canopy_add_library(physics
  SOURCES
    world.cc
    world_raycast.cc
  DEPS canopy::world_gen canopy::common Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::BULLET)
