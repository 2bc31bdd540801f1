# The planner's own files (wire module, swarm messages); each subfolder owns its CMakeLists.txt.
canopy_add_test(planner_test
  SOURCES
    wire_test.cc
    swarm_messages_test.cc
    plan_schedule_test.cc
    safety_monitor_test.cc
  DEPS canopy::planner)
foreach(sub mapping formation active_sensing autopilot)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
