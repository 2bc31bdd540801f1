# Placeholder until the render sources land.
add_library(canopy_render INTERFACE)
add_library(canopy::render ALIAS canopy_render)
target_include_directories(canopy_render INTERFACE ${PROJECT_SOURCE_DIR})
