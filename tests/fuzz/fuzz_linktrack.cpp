// libFuzzer harness of the linktrack decoder (see fuzz_targets.h for what it checks).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rolab::hw::fuzz::linktrack(data, size);
}
