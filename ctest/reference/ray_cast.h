// Independent CPU reference for the tests: brute-force ray casting against triangle soups.
// Written for the tests only; shares no code with the module. Double precision throughout.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace canopy::reference {

struct Triangle {
    glm::dvec3 a, b, c;
    uint32_t leafId = 0;   // 1-based leaf id; 0 = occluder
    uint32_t index = 0;    // triangle index in the source list
};

struct Hit {
    double t = 0;          // distance along the (unit) direction
    uint32_t leafId = 0;
    uint32_t triangle = 0;
    bool frontFacing = false;   // counter-clockwise as seen from the ray origin (glTF front)
    double u = 0, v = 0;        // barycentrics of b and c
};

// Möller–Trumbore without culling. Returns false for rays parallel to the plane (within 1e-14)
// and for hits with t < 0.
bool intersect(const glm::dvec3& origin, const glm::dvec3& direction, const Triangle& tri, Hit* hit);

// All hits along the ray, sorted by t (near to far).
std::vector<Hit> allHits(const glm::dvec3& origin, const glm::dvec3& direction, const std::vector<Triangle>& tris);

// Nearest hit; false when the ray hits nothing.
bool nearestHit(const glm::dvec3& origin, const glm::dvec3& direction, const std::vector<Triangle>& tris, Hit* hit);

// Builds the triangle list from flat arrays (positions xyz, triangle-list indices, per-vertex leaf id).
std::vector<Triangle> trianglesFrom(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                    const std::vector<uint32_t>& vertexLeafIds);

// Distance from point p (on the triangle's plane) to the nearest triangle edge, in scene units:
// used to state the "pixel centre on a shared edge" bound of raster-vs-ray comparisons.
double distanceToEdge(const glm::dvec3& p, const Triangle& tri);

}  // namespace canopy::reference
