# canopy_bench: one Google Benchmark executable. Each area's benchmark file is listed here
# explicitly; a file is compiled once its area has landed.
set(CANOPY_BENCH_FILES
  dynamics_bench.cc
  raycast_bench.cc
  gmm_bench.cc
  mapping_bench.cc
  formation_bench.cc
  dpso_bench.cc
  render_bench.cc
  simulation_bench.cc)
set(CANOPY_BENCH_SOURCES bench_main.cc)
foreach(f ${CANOPY_BENCH_FILES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND CANOPY_BENCH_SOURCES ${f})
  endif()
endforeach()
add_executable(canopy_bench ${CANOPY_BENCH_SOURCES})
target_link_libraries(canopy_bench PRIVATE
  canopy::experiments canopy::render canopy::planner canopy::vehicles canopy::physics
  canopy::world_gen canopy::common benchmark::benchmark ${OpenCV_LIBS})
target_include_directories(canopy_bench PRIVATE ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
canopy_set_warnings(canopy_bench)
