# Every third-party dependency is found here, once. All come from Debian packages
# (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
# Bullet's double-precision build: the float build reports false ray hits millimetres
# outside curved shapes.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
find_package(NLopt REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio ml)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(Threads REQUIRED)
if(CANOPY_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(CANOPY_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
