#include "fuzz_entry.h"

#include <canopy/gltf.h>

#include <cmath>

namespace canopy::fuzz {

bool fuzzGltf(const uint8_t* data, size_t size, std::string* whyBroken, bool* loaded) {
    // A directory that does not exist: external URIs in the input resolve to nothing.
    static const std::string kName = "/nonexistent-canopy-fuzz/input.gltf";
    gltf::LoadOptions options;  // textures decoded: stb's PNG/JPEG decoders are part of the surface
    scene::Scene scene;
    std::string error;
    const Result r = gltf::loadSceneFromMemory(data, size, kName, options, &scene, &error);
    if (loaded) *loaded = r == Result::Success;
    if (r != Result::Success) {
        if (error.rfind(kName + ": ", 0) != 0 || error.size() <= kName.size() + 2) {
            *whyBroken = "failure message does not name the input: '" + error + "'";
            return false;
        }
        return true;
    }
    for (const scene::Primitive& p : scene.primitives) {
        if (p.indices.size() % 3 != 0) {
            *whyBroken = p.name + ": index count not a multiple of 3";
            return false;
        }
        for (uint32_t i : p.indices)
            if (i >= p.positions.size()) {
                *whyBroken = p.name + ": index out of range after a successful load";
                return false;
            }
        for (const auto& v : p.positions)
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
                *whyBroken = p.name + ": non-finite position after a successful load";
                return false;
            }
    }
    return true;
}

}  // namespace canopy::fuzz
