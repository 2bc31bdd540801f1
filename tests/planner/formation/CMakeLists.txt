canopy_add_test(formation_test
  SOURCES
    formation_costs_test.cc
    formation_planner_test.cc
  DEPS canopy::planner canopy::world_gen canopy::common)
