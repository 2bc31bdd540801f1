canopy_add_test(world_gen_test
  SOURCES world_description_test.cc generators_test.cc world_io_test.cc
  DEPS canopy::world_gen)
