canopy_add_test(physics_test
  SOURCES world_test.cc world_raycast_test.cc ray_primitives_test.cc
  DEPS canopy::physics canopy::world_gen canopy::common)
