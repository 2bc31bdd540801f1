# planner/mapping: GMM map sharing, occupancy grid, ESDF (PAPER.md section 1).
list(APPEND CANOPY_PLANNER_SOURCES
  mapping/voxel_downsample.cc
  mapping/gmm.cc
  mapping/gmm_log_terms.cc
  mapping/map_message.cc
  mapping/resample.cc
  mapping/trunk_circles.cc
  mapping/occupancy_grid.cc
  mapping/min_plus_rows.cc
  mapping/esdf.cc
  mapping/map_builder.cc)
