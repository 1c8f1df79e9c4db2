# libFuzzer harnesses, one per decoder (-DROLAB_FUZZ=ON with clang++). The decoders and their
# dependencies are instrumented for coverage; ASan+UBSan come from ROLAB_SANITIZE (forced on).
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DROLAB_FUZZ=ON -DROLAB_BUILD_TESTS=OFF
#   ninja -C build-fuzz fuzz_dwm1001 && build-fuzz/bin/fuzz_dwm1001 -max_total_time=60 CORPUS_COPY tests/data/fuzz/dwm1001
# The committed seed corpus (tests/data/fuzz/<decoder>/) is also replayed by test_fuzz_corpus in
# the normal build.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ROLAB_FUZZ needs clang++ (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
target_compile_options(rolab_hw PRIVATE -fsanitize=fuzzer-no-link)
target_compile_options(rolab_core PRIVATE -fsanitize=fuzzer-no-link)
foreach(d dwm1001 linktrack pulson maxbotix)
  add_executable(fuzz_${d} fuzz_${d}.cpp)
  target_link_libraries(fuzz_${d} PRIVATE rolab::hw rolab_warnings rolab_codegen)
  target_compile_options(fuzz_${d} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${d} PRIVATE -fsanitize=fuzzer)
endforeach()
