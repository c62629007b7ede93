// Foliage fixtures the light-pass and bake tests share: a leaf mesh held in the vectors a
// GeometryDesc points at, owning handles for passes and bakes, and reading a light map's matrix
// and empty texels the way canopy.h documents them (restated here, not taken from the module).
#pragma once

#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/single_tree.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace canopy::test {

// The arrays of a GeometryDesc. Empty maskLayers / transparency mean "no masks" / "all opaque".
struct LeafMesh {
    std::vector<float> positions, texcoords, transparency;
    std::vector<uint32_t> leafIds, maskLayers, indices;
    uint32_t leafCount = 0;

    // A description pointing into this mesh (valid while the mesh lives and is not changed).
    GeometryDesc desc() const;
    // Appends a vertex at p (texcoord (0, 0), no mask layer) of leaf `leafId`; returns its index.
    uint32_t vertex(const glm::dvec3& p, uint32_t leafId);
    // Appends the quad a, b, c, d of leaf `leafId`: its four vertices and the triangles (a, b, c), (a, c, d).
    void quad(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d, uint32_t leafId);
};

// A random leaf orientation in Vec's precision: the normal drawn from `unit` (uniform in [-1, 1])
// until it lies in the unit ball and is not too short, normalised; u = normalize(normal x an axis
// away from it), v = normal x u.
template <class Vec>
struct LeafFrame {
    Vec normal, u, v;
};
template <class Vec, class Rng, class Dist>
LeafFrame<Vec> randomLeafFrame(Rng& rng, Dist& unit) {
    using T = typename Vec::value_type;
    LeafFrame<Vec> f;
    do f.normal = Vec(unit(rng), unit(rng), unit(rng));
    while (glm::length(f.normal) < T(0.1) || glm::length(f.normal) > T(1));
    f.normal = glm::normalize(f.normal);
    const Vec helper = std::abs(f.normal.x) < T(0.9) ? Vec(1, 0, 0) : Vec(0, 1, 0);
    f.u = glm::normalize(glm::cross(f.normal, helper));
    f.v = glm::cross(f.normal, f.u);
    return f;
}

// `count` square leaves (two triangles each, 4 vertices) with centres uniform in a ball of radius
// `radius` about the origin, random orientations, half edges in [halfMin, halfMax]; with
// `mixedTransparency` every fifth leaf opaque and the others' transparency uniform in [0, 0.9].
LeafMesh crownLeaves(uint32_t count, uint32_t seed, float radius, float halfMin, float halfMax, bool mixedTransparency);

struct FoliageMeshDeleter {
    void operator()(FoliageMesh* m) const { destroyFoliageMesh(m); }
};
using FoliageMeshPtr = std::unique_ptr<FoliageMesh, FoliageMeshDeleter>;

struct LightPassDeleter {
    void operator()(LightPass* p) const { destroyLightPass(p); }
    void operator()(SingleTreeLightPass* p) const { destroyLightPass(p); }
};
using LightPassPtr = std::unique_ptr<LightPass, LightPassDeleter>;
using SingleTreePassPtr = std::unique_ptr<SingleTreeLightPass, LightPassDeleter>;

struct BakeDeleter {
    void operator()(Bake* b) const { destroyBake(b); }
};
using BakePtr = std::unique_ptr<Bake, BakeDeleter>;

// LightMapInfo::worldToLight (column-major) in double.
glm::dmat4 matrixOf(const LightMapInfo& info);
// A texel no leaf covered: Zn = 1, 1 - Zf = 1, count 0.
inline bool isEmptyTexel(const float* t) { return t[0] == 1.f && t[1] == 1.f && t[3] == 0.f; }

}  // namespace canopy::test
