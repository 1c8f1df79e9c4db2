# Google Benchmark suites: built by default, never run by the tests.
# Run e.g. build/bin/bench_sim --benchmark_min_time=1 (Release builds only give meaningful numbers).
# bench_<name> links rolab::<name>, or the libraries in bench_libs_<name> when set.
set(bench_libs_range_model rolab::estimator Ceres::ceres)
set(bench_libs_ekf rolab::estimator)
set(bench_libs_rbpf rolab::estimator)
# The smoother's Plaza1 case reads the dataset (hw) with the replay's options (scenarios).
set(bench_libs_smoother rolab::estimator rolab::hw rolab::scenarios)
set(bench_libs_render rolab::render rolab::render_draw)  # the drawing code itself, not the plugin
foreach(b sim render range_model ekf rbpf smoother scenarios)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${b}.cpp)
    add_executable(bench_${b} bench_${b}.cpp)
    if(DEFINED bench_libs_${b})
      target_link_libraries(bench_${b} PRIVATE ${bench_libs_${b}} benchmark::benchmark rolab_warnings rolab_codegen)
    else()
      target_link_libraries(bench_${b} PRIVATE rolab::${b} benchmark::benchmark rolab_warnings rolab_codegen)
    endif()
  endif()
endforeach()
if(TARGET bench_smoother)
  target_compile_definitions(bench_smoother PRIVATE ROLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Peak memory of a 1000-particle, 50-beacon RBPF run, copy-on-write maps against deep copies.
add_executable(rbpf_memory rbpf_memory.cpp)
target_link_libraries(rbpf_memory PRIVATE rolab::estimator rolab::sim rolab_warnings rolab_codegen)
