// Independent CPU reference for the per-pixel AOVs (tests and measurement tools only; no module
// code): the exact transmittance of a directional light to a point, by ray casting in double
// precision through a bounding-volume hierarchy over world triangles; for a light at a position
// (spot, point), only the segment between the point and the light.
//
// Exact V at a point = the product of the transparencies of the leaves the ray from the point
// towards the light crosses, 0 as soon as it crosses an opaque caster (wood). Each leaf is counted
// once per ray (a flat leaf is crossed at most once; its two triangles share an edge a ray may hit
// twice). Receivers do not cast. Hits closer than `minDistance` are ignored (the surface itself).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <vector>

#include "ray_cast.h"

namespace canopy::reference {

class LightCasters {
public:
    // `triangles`: Triangle::leafId > 0 for leaves (1-based into `leafTransparency`), 0 for opaque
    // casters; Triangle::index is handed back to `holds`. `holds(triangle index, hit)`, when given,
    // says whether the surface is there at the hit (an alpha mask); null = every hit counts.
    LightCasters(std::vector<Triangle> triangles, std::vector<double> leafTransparency,
                 std::function<bool(uint32_t triangleIndex, const Hit& hit)> holds = nullptr);

    // Exact V at `point` for light travelling along `lightDirection` (normalised here).
    double transmittance(const glm::dvec3& point, const glm::dvec3& lightDirection, double minDistance) const;
    // Exact V at `point` for a light AT `lightPosition` (spot, point light): only what lies between
    // the point and the light casts (hits at distances in [minDistance, distance to the light)).
    double transmittanceFrom(const glm::dvec3& point, const glm::dvec3& lightPosition, double minDistance) const;
    // Every hit along the ray origin + t * direction (unit), t >= minDistance, unsorted.
    void hits(const glm::dvec3& origin, const glm::dvec3& direction, double minDistance, std::vector<Hit>* out) const;
    // The nearest hit along origin + t * direction (unit) with minDistance <= t < maxDistance (the
    // masks' holes skipped): what a path tracer follows (ctest/reference/path_tracer.h).
    bool nearest(const glm::dvec3& origin, const glm::dvec3& direction, double minDistance, double maxDistance, Hit* out) const;
    size_t triangleCount() const { return triangles_.size(); }
    // The triangles, in the BVH's order (Triangle::index says which one each was).
    const std::vector<Triangle>& triangles() const { return triangles_; }

private:
    struct Node {
        glm::dvec3 lo, hi;
        uint32_t first = 0, count = 0;  // leaf: triangles_[first, first + count); inner: count = 0
        uint32_t left = 0, right = 0;
    };
    uint32_t build(uint32_t first, uint32_t count, int depth);
    double transmittanceAlong(const glm::dvec3& point, const glm::dvec3& toLight, double minDistance, double maxDistance) const;

    std::vector<Triangle> triangles_;
    std::vector<double> leafTransparency_;
    std::function<bool(uint32_t, const Hit&)> holds_;
    std::vector<Node> nodes_;
};

}  // namespace canopy::reference
