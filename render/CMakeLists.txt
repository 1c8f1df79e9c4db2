rolab_module(render
  SOURCES renderer.cpp detail/gl_painter.cpp detail/layout.cpp image_io.cpp video_writer.cpp belief_log.cpp gif_writer.cpp
  DEPS rolab::core
  PRIVATE_DEPS PkgConfig::OSMESA opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
