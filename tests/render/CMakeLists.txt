rolab_add_test(render
  SOURCES renderer_test.cpp image_io_test.cpp video_writer_test.cpp layout_test.cpp belief_log_test.cpp
          gif_writer_test.cpp side_by_side_test.cpp
  DEPS rolab::render)
# End-to-end: rolab run, then rolab render of the same folder (runs the real binary).
rolab_add_test(render_cli SOURCES render_cli_test.cpp DEPS rolab::render)
add_dependencies(test_render_cli rolab)
