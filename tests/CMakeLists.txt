# Test suites mirror the source folders. Each subfolder owns its CMakeLists.txt.
add_subdirectory(common)
add_subdirectory(world_gen)
add_subdirectory(physics)
add_subdirectory(vehicles)
add_subdirectory(planner)
add_subdirectory(render)
add_subdirectory(experiments)
