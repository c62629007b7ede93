// libFuzzer target: glTF / GLB bytes -> canopy::gltf::loadSceneFromMemory (see fuzz_entry.h).
#include <cstdio>
#include <cstdlib>

#include "fuzz_entry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string whyBroken;
    if (!canopy::fuzz::fuzzGltf(data, size, &whyBroken)) {
        std::fprintf(stderr, "fuzz_gltf: invariant broken: %s\n", whyBroken.c_str());
        std::abort();
    }
    return 0;
}
