// The AOVs of one frame as files (`canopy render --aov`, `canopy animate --aov`): AOV.exr with float
// channels P.X P.Y P.Z (world position), N.X N.Y N.Z (shading normal), class (0 nothing, 1 foliage,
// 2 occluder, 3 receiver), V0, V1, ... (the transmittance applied to each light's direct light) and
// AOV.json beside it (the lights, leaf transparencies, model, camera, image size): what a ray cast
// needs to check the channels (docs/forest.md, "AOVs").
#pragma once

#include <canopy/scene.h>

#include <string>
#include <vector>

#include "scene_renderer.h"

namespace canopy::runner {

// One rendered frame: its image (with RenderSettings::aovs), its lights as given (render::frameLights)
// and its camera.
struct AovFrame {
    const render::RenderedImage& image;
    const std::vector<render::SceneLight>& lights;
    const render::Camera& camera;
};

// Writes PATH (.exr) and PATH's .json; `announce` (e.g. "canopy render") prints what was written,
// null prints nothing. False with a message naming PATH when the frame has no AOVs or a write fails.
bool writeAovs(const std::string& path, const scene::Scene& scene, const render::RenderSettings& settings, const AovFrame& frame,
               const char* announce, std::string* error);

}  // namespace canopy::runner
