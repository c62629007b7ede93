// The runner's wind options, shared by `canopy render` and `canopy animate` (docs/wind.md):
//   --wind STRENGTH[,DIR]  strength >= 0 (1 = a strong breeze; the pose saturates at 4), DIR the compass
//                          angle in degrees the wind blows towards (0 = +X, 90 = +Z; default 0)
//   --gust G               [0, 1]: the strength varies between STRENGTH and STRENGTH * (1 + G) (default 0.3)
//   --time T               seconds (default 0; any finite value)
#pragma once

#include <canopy/canopy.h>

#include <canopy/scene.h>

#include <CLI/CLI.hpp>

#include <string>

namespace canopy::runner {

struct WindOptions {
    std::string wind;  // "STRENGTH[,DIR]"; empty = no wind
    float gust = 0.3f;
    double time = 0.0;
    bool enabled() const { return !wind.empty(); }
};

void addWindOptions(CLI::App* cmd, WindOptions* options);
// The WindDesc the options describe; false with *error naming the option when malformed.
bool windFromOptions(const WindOptions& options, WindDesc* out, std::string* error);
// --save-posed: a .glb path whose folder exists (checked before any work).
bool checkPosedPath(const std::string& path, std::string* error);
// Writes `scene` posed at `wind` by the CPU twin of the shaders (canopy::scene::poseScene) to `path`
// (canopy::gltf::saveSceneGeometry): the geometry the light map of that frame was made from.
bool savePosedScene(const scene::Scene& scene, const WindDesc& wind, const std::string& path, std::string* error);

}  // namespace canopy::runner
