canopy_add_test(render_test
  SOURCES
    camera_test.cc
    demo_scene_test.cc
    egl_context_test.cc
    flight_video_test.cc
    hud_test.cc
    image_test.cc
    mesh_test.cc
    render_options_test.cc
    renderer_test.cc
    scene_geometry_test.cc
    topdown_figure_test.cc
    video_writer_test.cc
    views_test.cc
  DEPS canopy::render ${OpenCV_LIBS})
target_include_directories(render_test PRIVATE ${OpenCV_INCLUDE_DIRS})
