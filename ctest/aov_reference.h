// The AOVs' yardstick (tests, canopy_aov_error, the report's forest section): a scene's casters for
// the exact ray cast of ctest/reference/light_transmittance.h, and the error of a frame's V against
// it, per class. The scene model is only read (positions, leaf ids, materials, textures); no module
// code decides anything here.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "light_transmittance.h"

namespace canopy::test {

// Foliage triangles (leaf id, the leaf's transparency; alpha-masked materials are tested at the
// hit's uv) and occluder triangles (opaque) of `scene` in world space (instance sets flattened);
// receivers do not cast, unless `withReceivers` (the path tracer's scene: every surface, receivers
// as opaque triangles of leaf id 0). `materialOf`, when given, receives each triangle's material
// (Scene::materials index, -1 = default) by Triangle::index; `sourceOf`, when given, where each came
// from in a scene WITHOUT instance sets (flatten first with scene::expandInstances to read it).
struct CasterSource {
    uint32_t primitive = 0;   // Scene::primitives index
    uint32_t firstIndex = 0;  // the triangle's first entry in Primitive::indices
};
std::unique_ptr<reference::LightCasters> castersOf(const scene::Scene& scene, bool withReceivers = false,
                                                   std::vector<int>* materialOf = nullptr,
                                                   std::vector<CasterSource>* sourceOf = nullptr);

// Per-pixel AOV planes as canopy render writes them: P + class and V, row-major.
struct AovPlanes {
    uint32_t width = 0, height = 0;
    std::vector<glm::vec4> positionClass;  // xyz world position, w class (0 nothing, 1 foliage, 2 occluder, 3 receiver)
    std::vector<float> v;
};

struct ClassError {
    size_t pixels = 0;
    double meanAbsolute = 0.0, maxAbsolute = 0.0;
    double meanExact = 0.0, meanRendered = 0.0;  // mean V of the ray cast and of the frame
};
struct AovError {
    ClassError foliage, occluder, receiver;
    // Receivers where the ray cast or the frame says some light is lost (V < 0.99): the ground
    // under the crowns, without the open ground where both are 1.
    ClassError receiverShadowed;
};

// A light as AOV.json describes it: directional (the way it travels), or at a position (spot, point;
// a spot's pixels outside its cone, where it sheds no light, are left out of the error).
struct AovLight {
    enum class Kind { Directional, Spot, Point } kind = Kind::Directional;
    glm::dvec3 direction{0.0, -1.0, 0.0};
    glm::dvec3 position{0.0};
    double halfAngleDegrees = 90.0;
    double range = 1e300;  // spot, point: pixels beyond it are left out
    // The exact V at `point` (ctest/reference/light_transmittance.h); false when the light sheds nothing there.
    bool exact(const reference::LightCasters& casters, const glm::dvec3& point, double selfDistance, double* v) const;
};

// V against the exact ray cast from each pixel's P towards the light (the surface's own hit skipped:
// hits closer than `selfDistance`). Every `stride`-th pixel in x and y.
AovError aovError(const AovPlanes& aov, const reference::LightCasters& casters, const glm::dvec3& lightDirection,
                  double selfDistance, uint32_t stride = 1);
AovError aovError(const AovPlanes& aov, const reference::LightCasters& casters, const AovLight& light, double selfDistance,
                  uint32_t stride = 1);

}  // namespace canopy::test
