# Placeholder until the experiments sources land.
add_library(canopy_experiments INTERFACE)
add_library(canopy::experiments ALIAS canopy_experiments)
target_include_directories(canopy_experiments INTERFACE ${PROJECT_SOURCE_DIR})
if(CANOPY_BUILD_BENCH)
  add_subdirectory(bench)
endif()
