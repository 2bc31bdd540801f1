canopy_add_test(planner_mapping_test
  SOURCES
    voxel_downsample_test.cc
    gmm_test.cc
    gmm_log_terms_test.cc
    map_message_test.cc
    resample_test.cc
    raycast_test.cc
    trunk_circles_test.cc
    occupancy_grid_test.cc
    min_plus_rows_test.cc
    esdf_test.cc
    map_builder_test.cc
  DEPS canopy::planner canopy::world_gen canopy::test_support)
