rolab_add_test(render
  SOURCES test_renderer.cpp test_image_io.cpp test_video_writer.cpp test_layout.cpp test_belief_log.cpp
          test_gif_writer.cpp test_side_by_side.cpp
  DEPS rolab::render rolab::render_draw)
# End-to-end: rolab run, then rolab render of the same folder (runs the real binary).
rolab_add_test(render_cli SOURCES test_render_cli.cpp DEPS rolab::render rolab::render_draw)
add_dependencies(test_render_cli rolab)
# The legend of the default, indoor_nlos and Blanco (side-by-side) frames covers no beacon (runs the binary).
rolab_add_test(render_legend SOURCES test_legend_scenarios.cpp DEPS rolab::render rolab::render_draw)
add_dependencies(test_render_legend rolab)
