// The samples' VulkanHost in front of the bake driver (canopy/scene_bake.h, canopy::scene): a
// Canopy context on the host's device and the host's submitAndWait as the driver's submission.
// `canopy render` (render-time bake), `canopy bake`, the tests and the benchmarks bake through here;
// everything the bake computes is the driver's.
#pragma once

#include <canopy/scene.h>
#include <canopy/scene_bake.h>

#include <cstdint>
#include <string>

#include "vulkan_host.h"

namespace canopy::render {

using SceneBakeSettings = scene::SceneBakeSettings;

struct SceneBakeStats {
    uint32_t leaves = 0, faceSize = 0;
    double rasterMs = 0.0, countMs = 0.0;   // GPU time (readBakeTimings)
    double wallMs = 0.0;                    // whole call (context creation included), CPU wall clock
};

// Fills the baked ambient of every foliage primitive of `scene` (scene::bakeScene). Returns false
// with `error` naming the problem (no foliage, bad settings, a refused device or a failed Canopy
// call, with Canopy's messages); the scene is then left unchanged. `stats` and `result` (the
// driver's per-leaf samples, terms, framing and timings) may be null. Never throws.
bool bakeSceneInPlace(host::VulkanHost& host, scene::Scene& scene, const SceneBakeSettings& settings,
                      SceneBakeStats* stats, std::string* error, scene::SceneBakeResult* result = nullptr);

}  // namespace canopy::render
