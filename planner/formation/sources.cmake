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

# Debian's NLopt package exports only NLopt::nlopt (nlopt.hpp is a header-only wrapper over the C
# API), while planner/CMakeLists.txt links NLopt::nlopt_cxx: provide that name when it is missing.
if(NOT TARGET NLopt::nlopt_cxx)
  add_library(NLopt::nlopt_cxx INTERFACE IMPORTED)
  target_link_libraries(NLopt::nlopt_cxx INTERFACE NLopt::nlopt)
endif()
