# test_support: header-only scenes and map stand-ins shared by the test suites and canopy_bench
# (camera frames of a forest flight, occupancy maps, an exact distance field). No part of the
# onboard or simulator libraries links it.
add_library(canopy_test_support INTERFACE)
add_library(canopy::test_support ALIAS canopy_test_support)
target_include_directories(canopy_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(canopy_test_support INTERFACE canopy::planner canopy::world_gen)
