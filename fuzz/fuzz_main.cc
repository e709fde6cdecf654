// One libFuzzer binary per target of fuzz/targets.h, chosen at compile time
// (BATCHIRL_FUZZ_TARGET, set by CMake). Run through scripts/fuzz.
#include <cstdint>
#include <cstdlib>

#include "fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const batchirl::fuzz::Target* target = [] {
    const auto* t = batchirl::fuzz::find_target(BATCHIRL_FUZZ_TARGET);
    if (t == nullptr) std::abort();
    return t;
  }();
  return target->run(data, size);
}
