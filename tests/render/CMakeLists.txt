rolab_add_test(render
  SOURCES renderer_test.cpp image_io_test.cpp video_writer_test.cpp layout_test.cpp
  DEPS rolab::render)
