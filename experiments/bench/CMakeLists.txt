# canopy_bench: one Google Benchmark executable, each area's benchmark file listed explicitly.
add_executable(canopy_bench
  bench_main.cc
  dynamics_bench.cc
  raycast_bench.cc
  gmm_bench.cc
  mapping_bench.cc
  formation_bench.cc
  dpso_bench.cc
  render_bench.cc)
target_link_libraries(canopy_bench PRIVATE
  canopy::experiments canopy::render canopy::planner canopy::vehicles canopy::physics
  canopy::world_gen canopy::common canopy::test_support benchmark::benchmark ${OpenCV_LIBS})
target_include_directories(canopy_bench PRIVATE ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
canopy_set_warnings(canopy_bench)
