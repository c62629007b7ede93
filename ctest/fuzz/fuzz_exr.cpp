// libFuzzer target: EXR bytes -> canopy::exr::readExr (see fuzz_entry.h).
#include "fuzz_entry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return canopy::fuzz::runFuzzTarget("fuzz_exr", &canopy::fuzz::fuzzExr, data, size);
}
