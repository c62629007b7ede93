// canopy_picture's peers (docs/picture.md, "The peers' shading"): a peer is a shadowing technique, so
// in an engine its picture is the engine's shading with the peer's V in place of the depth map's.
// Here the engine is the sample renderer's baseline (Lambert + depth shadow map + constant ambient):
// per pixel its ambient (the baseline's ambient-only frame) plus its unshadowed sun (albedo, from
// the baseline's unlit frame, × the light colour × max(n·l, 0) with the AOV's shading normal), the
// sun times the peer's V. V is each canopy_peers method's (ctest/bench/peers: its own light pass over
// the same foliage, Canopy's light projection, the shared wood map) at the AOV's world positions, or
// the exact ray cast (peers::ExactReference) for the row whose shadowing has no error.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "peer_gpu.h"
#include "scene_renderer.h"

namespace canopy::picture {

// The baseline's shading with its V taken out, per pixel (row 0 = top).
struct BaselineParts {
    uint32_t width = 0, height = 0;
    std::vector<glm::dvec3> ambient;        // the ambient-only frame's colour
    std::vector<glm::dvec3> unshadowedSun;  // albedo × light colour × max(n·l, 0): the sun's term at V = 1
};

// `ambient`: the baseline's ambient-only frame; `albedo`: its unlit frame (Terms::None: the albedo);
// `aov`: the AOVs of either (the same geometry); `lightDirection`: where the light travels (any length).
BaselineParts baselineParts(const render::RenderedImage& ambient, const render::RenderedImage& albedo, const render::AovImages& aov,
                            const glm::dvec3& lightDirection, const glm::dvec3& lightColor);

// The picture with V in the baseline's place: ambient + unshadowed sun × V at every pixel (sun × V
// alone without `withAmbient`). `v` has one value per pixel.
std::vector<glm::dvec3> composeWithV(const BaselineParts& parts, const std::vector<float>& v, bool withAmbient);

// One shadowing technique's V at every pixel (1 where nothing is drawn) and its GPU times.
struct PixelVisibility {
    std::string name;       // a canopy_peers method (`method=`), or "exact"
    std::vector<float> v;
    double lightPassMs = 0.0;  // median of the reps: its light pass(es); the temporal hashed map: one frame's
    double lookupMs = 0.0;     // median of the reps: its lookup alone (no wood term) at every covered pixel
};

struct PeerRun {
    uint32_t mapSize = 0;
    size_t points = 0;          // covered pixels looked up
    double occluderMapMs = 0.0;  // the shared wood map (every method's wood term; in no row)
    std::vector<PixelVisibility> rows;
};

// Each of `methods` (canopy_peers names) at every covered pixel of `aov`, the wood's shadow included,
// with its light pass over `tree`'s foliage at `mapSize` under `lightDirection`; then the exact ray
// cast's V (name "exact"). The leaf: with `straightTransparency` the paper's (its transparency passes
// the light straight, as canopy_peers compares the methods), else the physical leaf's straight beam
// (renderer's LeafModel::Physical, the path tracer's leaf): only the alpha mask's holes pass it, the
// leaves' transparency set to 0 (every method's opaque leaf). False with `error` on an unknown name or a failed pass.
bool peerVisibilities(host::VulkanHost& host, const scene::Scene& tree, const render::AovImages& aov, const glm::dvec3& lightDirection,
                      uint32_t mapSize, const std::vector<std::string>& methods, bool straightTransparency, uint32_t reps, PeerRun* out,
                      std::string* error);

// The methods `--peers` names: a comma list of canopy_peers methods, or "all" (every one but Canopy's
// own models and the 8-slice opacity maps). False with `error` naming the unknown one.
bool parsePeerList(const std::string& list, std::vector<std::string>* out, std::string* error);

}  // namespace canopy::picture
