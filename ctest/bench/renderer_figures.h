// What the measurement tools that go through the sample renderer share (canopy_forest_figures,
// canopy_lights_figures): a frame's AOVs as the planes ctest/aov_reference.h compares with the exact
// ray cast, and the GPU times of a renderer's frames.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "scene_renderer.h"

namespace canopy::bench {

// The AOV planes with light `light`'s V; with `centre`, only the pixels whose P lies within `radius`
// of it (the others: class 0, left out of the error).
test::AovPlanes aovPlanesOf(const render::AovImages& aov, uint32_t light = 0, const glm::vec3* centre = nullptr,
                            float radius = 0.f);

// A renderer light as the exact ray cast of ctest/aov_reference.h takes it (an unset range: the
// renderer's, which reaches past the whole scene).
test::AovLight aovLightOf(const render::SceneLight& light);

// Settings for V against the exact ray cast of ctest/aov_reference.h, which passes each leaf's
// transparency alpha straight, as only the paper's leaf's light map does (the physical leaf's V is its
// holes' alone, docs/lighting.md "The leaf"): that leaf, the image and map sizes given, direct light only
// (V does not depend on the ambient: no bake needed).
render::RenderSettings vAgainstRayCastSettings(uint32_t width, uint32_t height, uint32_t lightMapSize);

// The embedded forest (scene::makeProceduralForest's defaults: `assets` procedural assets, 6 m apart) of
// `trees` trees, its first asset of `leaves` leaves.
scene::Scene embeddedForest(uint32_t trees, uint32_t leaves, uint32_t assets = scene::ProceduralForestParams{}.assets);

// Per call of timeFrames, the median over its frames of each stage (ms), appended.
struct FrameTimes {
    std::vector<double> light, depth, main, total;
};
// One untimed frame (pipelines, uploads), then `frames` timed frames of the renderer's settings
// (GPU timestamps, FrameTiming); their medians appended to `times`.
bool timeFrames(render::SceneRenderer& renderer, uint32_t frames, FrameTimes* times, std::string* error);
// The same for a frame of the caller's (e.g. its own lights).
bool timeFrames(render::SceneRenderer& renderer, render::FrameParams frame, uint32_t frames, FrameTimes* times,
                std::string* error);

}  // namespace canopy::bench
