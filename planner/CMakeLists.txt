# planner: onboard autonomy. Eigen, NLopt and Boost.Geometry only: no Bullet, GL or simulator.
# Each subfolder lists its own sources in sources.cmake (appending to CANOPY_PLANNER_SOURCES).
# The wire module (byte writer/reader, parse results), the swarm's own messages, the plan
# schedule, the safety monitor and the Autopilot that ties mapping, formation and active
# sensing together.
set(CANOPY_PLANNER_SOURCES
  wire.cc
  swarm_messages.cc
  plan_schedule.cc
  safety_monitor.cc
  autopilot.cc)
include(${CMAKE_CURRENT_SOURCE_DIR}/mapping/sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/formation/sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/active_sensing/sources.cmake)

canopy_add_library(planner
  SOURCES ${CANOPY_PLANNER_SOURCES}
  DEPS canopy::common Eigen3::Eigen Boost::boost
  PRIVATE_DEPS NLopt::nlopt)
