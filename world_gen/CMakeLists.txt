canopy_add_library(world_gen
  SOURCES
    world_description.cc
    generators.cc
    world_io.cc
  DEPS canopy::common Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
