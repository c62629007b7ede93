// Independent CPU reference for the light maps of spot and point lights (tests only; no module
// code): the ray from the light through a texel centre, and what the map must hold for it.
//
// A local light's map stores, per texel, the nearest and farthest leaf along the ray from the light
// position through the texel centre as linear DISTANCE from the light normalised to the light's
// [near, range]: depth = (t - near) / (range - near), t the Euclidean distance; and the
// opacity-weighted count of the leaves the ray meets with near <= t <= range.
//   * Spot: one perspective layer; texel (x, y) is the ray through clip ((2x + 1) / W - 1,
//     (2y + 1) / H - 1) of the layer's world -> clip matrix (any z, w = 1 after the divide).
//   * Point: six layers, the faces of a Vulkan cube map (spec, "Cube Map Face Selection"): layer f is
//     the face of major axis +X, -X, +Y, -Y, +Z, -Z; its texel (x, y) has s = (x + 0.5) / S,
//     t = (y + 0.5) / S, and its direction is (ma, sc, tc) put back on the axes with
//     sc = 2s - 1, tc = 2t - 1 (cubeTexelDirection below spells out each face).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>
#include <vector>

#include "ray_cast.h"

namespace canopy::reference {

// The unit direction of texel (x, y) of cube face `face` (0..5) of a size x size face.
glm::dvec3 cubeTexelDirection(uint32_t face, uint32_t x, uint32_t y, uint32_t size);
// The inverse: the face whose major axis `direction` has, and its (s, t) in [0, 1]^2.
uint32_t cubeFaceOf(const glm::dvec3& direction, glm::dvec2* st);

// The unit direction from `lightPosition` through texel (x, y) of a W x H perspective layer whose
// world -> clip matrix is `worldToClip` (inverted here in double).
glm::dvec3 perspectiveTexelDirection(const glm::dmat4& worldToClip, const glm::dvec3& lightPosition, uint32_t x, uint32_t y,
                                     uint32_t width, uint32_t height);

// What one texel of a local light's map holds for the hits of its ray (Hit::t = distance).
struct LightRaySummary {
    double zNear = std::numeric_limits<double>::infinity(), zFar = -std::numeric_limits<double>::infinity();
    double weight = 0.0;
    uint32_t hits = 0;
    bool empty() const { return hits == 0; }
};
// `opacity(hit)`: the leaf's count weight (1 - transparency). Hits outside [near, range] are not in the map.
template <typename Opacity>
LightRaySummary summariseLightRay(const std::vector<Hit>& hits, double nearDistance, double range, Opacity opacity) {
    LightRaySummary s;
    for (const Hit& h : hits) {
        if (h.t < nearDistance || h.t > range) continue;
        const double depth = (h.t - nearDistance) / (range - nearDistance);
        s.zNear = std::min(s.zNear, depth);
        s.zFar = std::max(s.zFar, depth);
        s.weight += opacity(h);
        ++s.hits;
    }
    return s;
}

}  // namespace canopy::reference
