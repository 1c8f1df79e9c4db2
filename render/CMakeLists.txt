# Linked into rolab: the belief log, the scenes built from it and the loader of the drawing plugin.
# No GL, no OpenCV (render/drawing.h).
rolab_module(render
  SOURCES belief_log.cpp drawing.cpp
  DEPS rolab::core
  PRIVATE_DEPS ${CMAKE_DL_LIBS})

# The drawing code (OSMesa, OpenCV, FFmpeg): one set of position-independent objects, linked into the
# plugin and, directly, into the render tests and benchmarks (rolab::render_draw).
add_library(rolab_render_draw OBJECT renderer.cpp detail/gl_painter.cpp detail/layout.cpp image_io.cpp
            video_writer.cpp gif_writer.cpp)
add_library(rolab::render_draw ALIAS rolab_render_draw)
set_target_properties(rolab_render_draw PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(rolab_render_draw
  PUBLIC rolab::core PkgConfig::OSMESA opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE PkgConfig::LIBAV rolab_warnings rolab_codegen)

# rolab_render.so beside the executables, where render::drawing() looks for it (/proc/self/exe).
add_library(rolab_render_plugin MODULE detail/plugin.cpp)
set_target_properties(rolab_render_plugin PROPERTIES PREFIX "" OUTPUT_NAME rolab_render
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(rolab_render_plugin PRIVATE rolab_render_draw rolab_warnings rolab_codegen)
# --as-needed: the plugin records only the libraries it calls (not all that OpenCV's targets name).
target_link_options(rolab_render_plugin PRIVATE LINKER:--as-needed)
# --no-undefined: a symbol the plugin lacks is a link error here, not a dlopen error at run time.
# Not with the sanitizers: clang leaves their runtime to the executable, so a module refers to it.
if(NOT ROLAB_SANITIZE)
  target_link_options(rolab_render_plugin PRIVATE LINKER:--no-undefined)
endif()
# Whatever links the loader gets the plugin built too (rolab, the tests that run it).
add_dependencies(rolab_render rolab_render_plugin)
