// libFuzzer harness of the dwm1001 decoder (see fuzz_targets.h for what it checks).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rolab::hw::fuzz::dwm1001(data, size);
}
