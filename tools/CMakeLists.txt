# The composition root: the only target that links every module.
add_library(rolab_tools STATIC cli.cpp process.cpp staged_dir.cpp results_table.cpp pipeline.cpp commands.cpp study.cpp study_runs.cpp live.cpp table.cpp render_cmd.cpp inspect.cpp keys_cmd.cpp calibrate.cpp report.cpp compare.cpp)
add_library(rolab::tools ALIAS rolab_tools)
target_include_directories(rolab_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rolab_tools PUBLIC rolab::core rolab::scenarios rolab::sim rolab::hw rolab::estimator
                      rolab::eval rolab::render PRIVATE rolab_warnings rolab_codegen)

# rolab study calls tools/plot_study.py; a copy beside the binary, the source folder as fallback.
target_compile_definitions(rolab_tools PRIVATE ROLAB_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
configure_file(plot_study.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/plot_study.py COPYONLY)
# rolab run calls tools/plot_run.py the same way (tools/process.h).
configure_file(plot_run.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/plot_run.py COPYONLY)

add_executable(rolab main.cpp)
target_link_libraries(rolab PRIVATE rolab::tools rolab_warnings rolab_codegen)
# rolab --version: the project version, build type (here) and git revision (build_info.h, refreshed at
# every build by tools/version.cmake).
add_custom_target(rolab_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.h
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.h)
add_dependencies(rolab rolab_build_info)
target_include_directories(rolab PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(rolab PRIVATE ROLAB_VERSION="${PROJECT_VERSION}" ROLAB_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
