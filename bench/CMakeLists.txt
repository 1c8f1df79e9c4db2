# Google Benchmark suites: built by default, never run by the tests.
# Run e.g. build/bin/bench_sim --benchmark_min_time=1 (Release builds only give meaningful numbers).
foreach(b sim render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${b}.cpp)
    add_executable(bench_${b} bench_${b}.cpp)
    target_link_libraries(bench_${b} PRIVATE rolab::${b} benchmark::benchmark rolab_warnings)
  endif()
endforeach()
