# Placeholder until the vehicles sources land.
add_library(canopy_vehicles INTERFACE)
add_library(canopy::vehicles ALIAS canopy_vehicles)
target_include_directories(canopy_vehicles INTERFACE ${PROJECT_SOURCE_DIR})
