// The runner's `--light` option: one light per use (repeatable), written
//   directional:DIR[:RGB]    spot:POS:DIR:HALF_ANGLE_DEGREES[:RGB]    point:POS[:RGB]
// with DIR, POS, RGB as x,y,z. `--light-dir x,y,z` stays as the shorthand for one directional light.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "render_settings.h"
#include "scene_lights.h"

namespace canopy::runner {

// One `--light` value; false with a message naming the value and the part that is wrong.
bool parseLightOption(const std::string& text, render::SceneLight* out, std::string* error);
// An x,y,z option value (--camera-pos, --light-dir, ...): three finite numbers; false with a message
// naming `option` and the value otherwise.
bool parseVec3Option(const std::string& text, const char* option, glm::vec3* out, std::string* error);
// The view both `canopy render` and `canopy animate` take: --light-dir, --camera-pos, --camera-target
// (each "x,y,z"; empty: the renderer's default) into the settings; refused by name when malformed, the
// light direction zero or the camera at its target.
struct ViewOptions {
    std::string lightDir, cameraPos, cameraTarget;
};
bool viewFromOptions(const ViewOptions& options, render::RenderSettings* settings, std::string* error);
// --inner-cascades-reach: auto (-1, from the view), off (0) or a finite distance > 0 into
// RenderSettings::innerCascadesReach's form; false for anything else.
bool innerReachFromText(const std::string& text, float* out);
// --light-lookup, the same for `canopy render` and `canopy animate`: nearest (the default), filtered or
// smooth into `value`; lightLookupFromName turns the checked value into the renderer's setting.
void addLightLookupOption(CLI::App* cmd, std::string* value);
render::LightLookup lightLookupFromName(const std::string& name);
// Every `--light` value in order; at most render::kMaxSceneLights.
bool parseLightOptions(const std::vector<std::string>& texts, std::vector<render::SceneLight>* out, std::string* error);

}  // namespace canopy::runner
