canopy_add_test(planner_active_sensing_test
  SOURCES
    fov_geometry_test.cc
    perception_test.cc
    yaw_cost_test.cc
    dpso_test.cc
    dpso_message_test.cc
    yaw_plan_test.cc
  DEPS canopy::planner canopy::world_gen canopy::test_support)
