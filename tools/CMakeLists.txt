# The composition root: the only target that links every module.
add_library(rolab_tools STATIC pipeline.cpp commands.cpp)
add_library(rolab::tools ALIAS rolab_tools)
target_include_directories(rolab_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rolab_tools PUBLIC rolab::core rolab::scenarios rolab::sim rolab::hw rolab::estimator
                      rolab::eval rolab::render PRIVATE rolab_warnings)

add_executable(rolab main.cpp)
target_link_libraries(rolab PRIVATE rolab::tools rolab_warnings)
