// The runner's `--light` option: one light per use (repeatable), written
//   directional:DIR[:RGB]    spot:POS:DIR:HALF_ANGLE_DEGREES[:RGB]    point:POS[:RGB]
// with DIR, POS, RGB as x,y,z. `--light-dir x,y,z` stays as the shorthand for one directional light.
#pragma once

#include <string>
#include <vector>

#include "scene_lights.h"

namespace canopy::runner {

// One `--light` value; false with a message naming the value and the part that is wrong.
bool parseLightOption(const std::string& text, render::SceneLight* out, std::string* error);
// Every `--light` value in order; at most render::kMaxSceneLights.
bool parseLightOptions(const std::vector<std::string>& texts, std::vector<render::SceneLight>* out, std::string* error);

}  // namespace canopy::runner
