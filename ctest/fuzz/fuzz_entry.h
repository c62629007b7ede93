// Entry points shared by the libFuzzer targets (clang, CANOPY_FUZZ=ON) and the regression replay
// test (any compiler): each feeds one input to a Canopy loader and checks what a caller relies on.
// They return false when an invariant is broken (the fuzz targets turn that into a crash).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace canopy::fuzz {

// canopy::gltf::loadSceneFromMemory on `data`. Success: every index is in range and every position
// finite. Failure: the message is non-empty and starts with the input's name.
bool fuzzGltf(const uint8_t* data, size_t size, std::string* whyBroken, bool* loaded = nullptr);

// canopy::exr::readExr on `data` (written to a temporary file, as readExr takes a path). Success:
// rgba holds width*height*4 floats. Failure: the message starts with the path.
bool fuzzExr(const uint8_t* data, size_t size, std::string* whyBroken, bool* loaded = nullptr);

// The body of a libFuzzer target: one input through `entry`; a broken invariant is named on stderr
// after `target` and turned into a crash (what libFuzzer records as a finding).
inline int runFuzzTarget(const char* target, bool (*entry)(const uint8_t*, size_t, std::string*, bool*), const uint8_t* data,
                         size_t size) {
    std::string whyBroken;
    if (!entry(data, size, &whyBroken, nullptr)) {
        std::fprintf(stderr, "%s: invariant broken: %s\n", target, whyBroken.c_str());
        std::abort();
    }
    return 0;
}

}  // namespace canopy::fuzz
