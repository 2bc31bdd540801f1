# Headless renderer. GL functions come from GLVND's libOpenGL (OpenGL::OpenGL), which dispatches
# to the vendor of the current EGL context (Mesa llvmpipe or NVIDIA); no loader is needed.
canopy_add_library(render
  SOURCES
    camera.cc
    egl_context.cc
    flight_video.cc
    gl_util.cc
    hud.cc
    image.cc
    mesh.cc
    renderer.cc
    scene_frame.cc
    scene_geometry.cc
    topdown_figure.cc
    video_writer.cc
    views.cc
  DEPS canopy::world_gen canopy::common Eigen3::Eigen
  PRIVATE_DEPS OpenGL::EGL OpenGL::OpenGL ${OpenCV_LIBS})
target_include_directories(canopy_render PRIVATE ${OpenCV_INCLUDE_DIRS})
