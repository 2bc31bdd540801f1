# The planner's own files (wire module, swarm messages, plan schedule, safety monitor, the
# distance-field decorators); each subfolder owns its CMakeLists.txt.
canopy_add_test(planner_test
  SOURCES
    wire_test.cc
    swarm_messages_test.cc
    plan_schedule_test.cc
    safety_monitor_test.cc
    flight_band_field_test.cc
  DEPS canopy::planner)
add_subdirectory(mapping)
add_subdirectory(formation)
add_subdirectory(active_sensing)
add_subdirectory(autopilot)
