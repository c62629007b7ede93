#include "scene_lights.h"

#include <algorithm>
#include <cmath>

namespace canopy::render {

const char* lightTypeName(LightType kind) {
    switch (kind) {
        case LightType::Spot: return "spot";
        case LightType::Point: return "point";
        default: return "directional";
    }
}

namespace {

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

bool checkSceneLight(const SceneLight& light, const std::string& what, std::string* error) {
    auto bad = [&](const std::string& why) {
        *error = what + ": " + why;
        return false;
    };
    if (light.kind != LightType::Point && (!finite(light.direction) || glm::length(light.direction) < 1e-6f))
        return bad("the direction must be a finite, non-zero vector");
    if (light.kind != LightType::Directional && !finite(light.position)) return bad("the position must be finite");
    if (light.kind == LightType::Spot && !(light.halfAngleDegrees > 0.f && light.halfAngleDegrees <= kMaxSpotConeDegrees))
        return bad("the spot's half angle " + std::to_string(light.halfAngleDegrees) + " degrees is outside (0, " +
                   std::to_string(int(kMaxSpotConeDegrees)) +
                   "]: one perspective map covers at most that (for a wider cone use a point light)");
    if (light.color && !(finite(*light.color) && light.color->x >= 0.f && light.color->y >= 0.f && light.color->z >= 0.f))
        return bad("the colour must be finite and non-negative");
    if (light.range && !(std::isfinite(*light.range) && *light.range > 0.f)) return bad("the range must be finite and > 0");
    return true;
}

SceneLight resolveLight(const SceneLight& light, const glm::vec3& sunColor, const glm::vec3& sceneLo, const glm::vec3& sceneHi,
                        const glm::vec3& foliageCentre) {
    SceneLight out = light;
    out.direction = light.kind == LightType::Point ? glm::vec3(0.f, -1.f, 0.f) : glm::normalize(light.direction);
    if (light.kind == LightType::Directional) {
        if (!out.color) out.color = sunColor;
        return out;
    }
    if (!out.range) {
        float farthest = 0.f;
        for (int corner = 0; corner < 8; ++corner) {
            const glm::vec3 c((corner & 1) ? sceneHi.x : sceneLo.x, (corner & 2) ? sceneHi.y : sceneLo.y,
                              (corner & 4) ? sceneHi.z : sceneLo.z);
            farthest = std::max(farthest, glm::length(c - light.position));
        }
        out.range = std::max(1.01f * farthest, 1e-3f);
    }
    if (!out.color) {
        const float d = std::max(glm::length(foliageCentre - light.position), 1e-3f);
        out.color = sunColor * d * d;
    }
    return out;
}

}  // namespace canopy::render
