canopy_add_test(experiments_test
  SOURCES
    config_io_test.cc
    scenario_test.cc
    reference_trajectory_test.cc
    metrics_test.cc
    run_directory_test.cc
    simulation_test.cc
  DEPS canopy::experiments)
