# Header-only helpers every library may use: checks, seeded random numbers, angles.
add_library(canopy_common INTERFACE)
add_library(canopy::common ALIAS canopy_common)
target_include_directories(canopy_common INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(canopy_common INTERFACE Eigen3::Eigen)
