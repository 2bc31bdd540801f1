# Test suites mirror the source folders. Each subfolder owns its CMakeLists.txt.
foreach(sub common world_gen physics vehicles planner render experiments)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
