// Independent CPU reference for instanced foliage (tests and measurement tools only; no module
// code): one object-space triangle list placed by many 3x4 object -> world transforms, in double.
// Rays are culled against each instance's world box before the triangles are tested.
#pragma once

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <vector>

#include "ray_cast.h"

namespace canopy::reference {

// Row-major 3x4 object -> world affine: [m00 m01 m02 tx | m10 m11 m12 ty | m20 m21 m22 tz].
using Transform34 = std::array<float, 12>;
inline constexpr Transform34 kIdentityTransform = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

struct InstancedScene {
    // Builds world triangles and boxes. Triangle::index is the triangle's index in the object list;
    // Triangle::leafId its leaf id. Instances are numbered in transform order.
    InstancedScene(const std::vector<float>& objectPositions, const std::vector<uint32_t>& indices,
                   const std::vector<uint32_t>& vertexLeafIds, const std::vector<Transform34>& transforms);

    size_t instanceCount() const { return boxes_.size(); }
    size_t trianglesPerInstance() const { return perInstance_; }
    const Triangle& triangle(size_t instance, size_t t) const { return world_[instance * perInstance_ + t]; }
    // Instances whose world box, grown by `grow` on every side, the infinite line through origin
    // along direction crosses.
    std::vector<uint32_t> candidates(const glm::dvec3& origin, const glm::dvec3& direction, double grow) const;
    // Every hit along the ray (t >= 0), near to far; Hit::triangle is instance * trianglesPerInstance + t.
    std::vector<Hit> allHits(const glm::dvec3& origin, const glm::dvec3& direction) const;

private:
    struct Box {
        glm::dvec3 lo, hi;
    };
    std::vector<Triangle> world_;
    std::vector<Box> boxes_;
    size_t perInstance_ = 0;
};

// The exact transmittance from p towards the light (toLight unit): the product of the transparencies
// (per leaf id - 1) of every leaf the ray meets beyond `skip` (p's own leaf, at t ~ 0, excluded).
double transmittance(const InstancedScene& scene, const std::vector<float>& transparency, const glm::dvec3& p,
                     const glm::dvec3& toLight, double skip = 1e-4);

// A transform from rotation about +Y (radians), per-axis scale and translation (T * R * S).
Transform34 trsTransform(double yaw, const glm::dvec3& scale, const glm::dvec3& translation);
// The same transform applied to a point, in double.
glm::dvec3 transformPoint(const Transform34& t, const glm::dvec3& p);

}  // namespace canopy::reference
