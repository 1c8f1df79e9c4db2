rolab_module(render SOURCES renderer.cpp DEPS rolab::core PRIVATE_DEPS PkgConfig::OSMESA opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
