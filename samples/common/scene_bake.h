// Bake a scene's foliage ambient in place (paper sect. 3.1 + Eq. 3), on the host's device.
//
// One call does the whole chain the `canopy render` runner (render-time bake) and, later,
// `canopy bake` need: buildCanopyGeometry (foliage + occluders, alpha masks) -> createBake /
// recordBake / readBakeCounts -> per-leaf LeafSample (area, front normal and mask coverage
// from the leaf's own triangles) -> canopy::computeAmbient -> per-vertex Primitive::ambientFront /
// ambientBack / visibility of every foliage primitive. Afterwards Scene::hasBakedAmbient() is true.
//
// Colours of Eq. 3: I = I' = the environment (a constant colour unless `environment` is given);
// C = C' = the leaf's material base colour factor (linear RGB) unless overridden. The renderer
// shows the baked A modulated by the base colour TEXTURE only (the factor is already in A).
#pragma once

#include <canopy/ambient.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "vulkan_host.h"

namespace canopy::render {

struct SceneBakeSettings {
    uint32_t resolution = 256;      // N per cube face (16..4096); ~60 ms for the 4000-leaf tree on lavapipe
    uint32_t supersample = 1;       // s
    uint32_t maskSize = 256;        // alpha masks resampled to maskSize^2
    double exponent = 1.0;          // n of Eq. 3
    Normalisation normalisation = Normalisation::PerLeaf;
    double referenceCount = 0.0;    // Paper normalisation: V0 (<= 0: the median leaf)
    glm::dvec3 ambientColor{0.22, 0.25, 0.30};   // constant I = I' (matches RenderSettings::ambientColor)
    const Environment* environment = nullptr;     // optional: replaces the constant colour
    // C and C': unset = each leaf's material base colour factor.
    std::optional<glm::dvec3> frontColor, backColor;
};

struct SceneBakeStats {
    uint32_t leaves = 0, faceSize = 0;
    double rasterMs = 0.0, countMs = 0.0;   // GPU time (readBakeTimings)
    double wallMs = 0.0;                    // whole call, CPU wall clock
};

// Fills the baked ambient of every foliage primitive of `scene`. Returns false with `error` naming
// the problem (no foliage, bad settings, a refused device or a failed Canopy call); the scene is
// then left unchanged. Never throws.
bool bakeSceneInPlace(host::VulkanHost& host, scene::Scene& scene, const SceneBakeSettings& settings,
                      SceneBakeStats* stats, std::string* error);

}  // namespace canopy::render
