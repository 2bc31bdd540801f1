# Active sensing (Sec. IV, Peng et al.): FOV geometry, yaw cost, DPSO, yaw plans.
list(APPEND CANOPY_PLANNER_SOURCES
  active_sensing/fov_geometry.cc
  active_sensing/perception.cc
  active_sensing/yaw_cost.cc
  active_sensing/dpso.cc
  active_sensing/dpso_message.cc
  active_sensing/yaw_plan.cc)
