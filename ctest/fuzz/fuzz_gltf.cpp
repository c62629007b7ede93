// libFuzzer target: glTF / GLB bytes -> canopy::gltf::loadSceneFromMemory (see fuzz_entry.h).
#include "fuzz_entry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return canopy::fuzz::runFuzzTarget("fuzz_gltf", &canopy::fuzz::fuzzGltf, data, size);
}
