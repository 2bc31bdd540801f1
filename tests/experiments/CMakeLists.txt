canopy_add_test(experiments_test
  SOURCES
    config_io_test.cc
    scenario_test.cc
    reference_trajectory_test.cc
    metrics_test.cc
    run_directory_test.cc
    simulation_test.cc
    flight_recorder_test.cc
    crash_monitor_test.cc
    world_oracle_test.cc
    scan_memo_test.cc
    sweep_test.cc
  DEPS canopy::experiments canopy::test_support)

# Batch engines end to end (local, GNU parallel, single-node Slurm on loopback) and the report.
add_test(NAME experiments_batch_engines
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/engines_test.sh $<TARGET_FILE:canopy>)
set_tests_properties(experiments_batch_engines PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The CLI keeps users' files and never passes a path to a shell (issue: reliability).
add_test(NAME experiments_cli_safety
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_safety_test.sh $<TARGET_FILE:canopy>)
set_tests_properties(experiments_cli_safety PROPERTIES TIMEOUT 300)

# Seeded mutants of a resolved built-in scenario, and damaged run directories fed to render
# and report: exit 2 with the file (and line), or a run to finite outputs; no crash, no hang.
add_test(NAME experiments_scenario_fuzz
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scenario_fuzz.py $<TARGET_FILE:canopy> 120 1)
set_tests_properties(experiments_scenario_fuzz PROPERTIES TIMEOUT 900)
