// The lights of a frame of the sample renderer: directional (the sun), spot and point lights, each
// with its own Canopy light pass and map (light_stage), summed by the main pass's shading. The
// runner's `--light` option (samples/canopy/light_options.cpp) builds these.
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace canopy::render {

// The kinds of light are the module's (canopy::LightType): one vocabulary from the command line to the pass.
const char* lightTypeName(LightType kind);

// The most lights one frame shades (the main pass's light block and map bindings).
inline constexpr uint32_t kMaxSceneLights = 8;

struct SceneLight {
    LightType kind = LightType::Directional;
    glm::vec3 direction{-0.45f, -1.0f, -0.35f};  // directional, spot: the way the light travels
    glm::vec3 position{0.f};                     // spot, point: world position
    float halfAngleDegrees = 30.f;               // spot: the cone's half angle (its map covers it)
    // Directional: the radiance (unset: RenderSettings::lightColor). Spot and point: the intensity,
    // irradiance at 1 world unit (unset: the sun's colour scaled so the irradiance at the foliage's
    // centre is that colour).
    std::optional<glm::vec3> color;
    // Spot and point: how far the light reaches (its map's depth range ends there). Unset: just beyond
    // the farthest corner of the scene's bounds.
    std::optional<float> range;
};

// Checks one light: finite vectors, a non-zero direction, a spot half angle in (0, kMaxSpotConeDegrees],
// a colour of finite non-negative values, a positive range. Names the light (`what`) in the message.
bool checkSceneLight(const SceneLight& light, const std::string& what, std::string* error);

// A spot's inner cone (full strength) as a fraction of its half angle (LightDesc::innerConeDegrees).
inline constexpr float kSpotInnerConeFraction = 0.8f;

}  // namespace canopy::render

namespace canopy::render {

// What the renderer fills in for the scene: the range (unset: just beyond the farthest corner of the
// scene's bounds from the light) and the colour (directional unset: `sunColor`; spot and point unset:
// sunColor x d^2 with d the distance to `foliageCentre`, so the irradiance there is the sun's).
SceneLight resolveLight(const SceneLight& light, const glm::vec3& sunColor, const glm::vec3& sceneLo, const glm::vec3& sceneHi,
                        const glm::vec3& foliageCentre);

}  // namespace canopy::render
