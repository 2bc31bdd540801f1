# planner: onboard autonomy. Eigen, NLopt and Boost.Geometry only: no Bullet, GL or simulator.
# Each subfolder lists its own sources in sources.cmake (appending to CANOPY_PLANNER_SOURCES).
# The wire module (byte writer/reader, parse results) and the swarm's own messages need nothing
# of the subfolders.
set(CANOPY_PLANNER_SOURCES wire.cc swarm_messages.cc plan_schedule.cc safety_monitor.cc)
foreach(sub mapping formation active_sensing)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/sources.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${sub}/sources.cmake)
  endif()
endforeach()
# The Autopilot ties mapping, formation and active sensing together.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mapping/sources.cmake AND
   EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/formation/sources.cmake AND
   EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/active_sensing/sources.cmake)
  list(APPEND CANOPY_PLANNER_SOURCES autopilot.cc)
endif()

if(CANOPY_PLANNER_SOURCES)
  canopy_add_library(planner
    SOURCES ${CANOPY_PLANNER_SOURCES}
    DEPS canopy::common Eigen3::Eigen Boost::boost
    PRIVATE_DEPS NLopt::nlopt)
else()
  add_library(canopy_planner INTERFACE)
  add_library(canopy::planner ALIAS canopy_planner)
  target_include_directories(canopy_planner INTERFACE ${PROJECT_SOURCE_DIR})
  target_link_libraries(canopy_planner INTERFACE canopy::common Eigen3::Eigen Boost::boost)
endif()
