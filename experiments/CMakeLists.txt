canopy_add_library(experiments
  SOURCES
    config_io.cc
    scenario.cc
    builtin_scenarios.cc
    reference_trajectory.cc
    metrics.cc
    event_log.cc
    flight_recorder.cc
    crash_monitor.cc
    scan_memo.cc
    swarm_comms.cc
    world_oracle.cc
    reference_mission.cc
    formation_mission.cc
    trial_builder.cc
    simulation.cc
    run_directory.cc
    process.cc
    trial.cc
    batch.cc
    sweep.cc
    flight_render.cc
  DEPS canopy::render canopy::vehicles canopy::physics canopy::world_gen canopy::planner canopy::common
       yaml-cpp nlohmann_json::nlohmann_json fmt::fmt)

add_executable(canopy main.cc)
target_link_libraries(canopy PRIVATE canopy::experiments CLI11::CLI11)
target_compile_definitions(canopy PRIVATE
  CANOPY_REPORT_SCRIPT_PATH="${CMAKE_CURRENT_SOURCE_DIR}/report/report.py")
canopy_set_warnings(canopy)

if(CANOPY_BUILD_BENCH)
  add_subdirectory(bench)
endif()
