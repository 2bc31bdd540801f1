# Placeholder until the physics sources land.
add_library(canopy_physics INTERFACE)
add_library(canopy::physics ALIAS canopy_physics)
target_include_directories(canopy_physics INTERFACE ${PROJECT_SOURCE_DIR})
