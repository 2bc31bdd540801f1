canopy_add_test(formation_test
  SOURCES
    formation_test.cc
    formation_distortion_test.cc
    uniform_bspline_test.cc
    min_accel_polynomial_test.cc
    astar_front_end_test.cc
    formation_costs_test.cc
    nlopt_adapter_test.cc
    formation_planner_test.cc
    stgo_test.cc
  DEPS canopy::planner canopy::world_gen canopy::common canopy::test_support)
