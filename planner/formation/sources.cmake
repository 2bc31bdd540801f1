# Formation motion planning (PAPER.md section 3). Included by planner/CMakeLists.txt.
list(APPEND CANOPY_PLANNER_SOURCES
  formation/formation.cc
  formation/formation_distortion.cc
  formation/uniform_bspline.cc
  formation/min_accel_polynomial.cc
  formation/astar_front_end.cc
  formation/formation_costs.cc
  formation/nlopt_adapter.cc
  formation/formation_planner.cc
  formation/stgo.cc)
