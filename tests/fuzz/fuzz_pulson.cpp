// libFuzzer harness of the pulson decoder (see fuzz_targets.h for what it checks).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rolab::hw::fuzz::pulson(data, size);
}
