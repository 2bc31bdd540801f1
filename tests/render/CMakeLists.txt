canopy_add_test(render_test
  SOURCES
    renderer_test.cc
  DEPS canopy::render ${OpenCV_LIBS})
target_include_directories(render_test PRIVATE ${OpenCV_INCLUDE_DIRS})
