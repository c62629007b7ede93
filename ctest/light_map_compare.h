// Every texel of an instanced light pass's layers against the independent CPU ray caster
// (ctest/reference/instanced_scene.h), texel-exact as the forest tests define it: for every texel
// centre a ray along the light, built from the cascade's matrix inverted in double, gives the nearest
// and farthest leaf depth and the opacity-weighted count; texel centres within the rasteriser's vertex
// snap of a projected edge (widened by float rounding) are excluded. Shared by test_forest_light and
// test_wind (gtest assertions; not part of canopy_test_support, which the bench tools link).
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "instanced_scene.h"
#include "leaf_fixtures.h"

namespace canopy::test {

// Records `frame` (its consumer must be a transfer-source state), submits, reads every layer back
// (RGBA floats per texel, decoded from the pass's encoding as test::readEncodedLayer does); readLayers
// only reads.
std::vector<std::vector<float>> renderFrame(LightPass* pass, const LightPassFrame& frame);
std::vector<std::vector<float>> readLayers(const LightPass* pass);

double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b);
// Whether `p` lies closer than `distance` to an edge of the triangle `corners` (texel units): the
// texel centres that the rasteriser's vertex snap may put on either side of a leaf's edge.
bool nearTriangleEdge(glm::dvec2 p, std::span<const glm::dvec2, 3> corners, double distance);
// Where `worldToLight` puts the world point `w` on a W x H map: texel coordinates x in [0, W], y in
// [0, H] and the clip depth z.
glm::dvec3 toTexel(const glm::dmat4& worldToLight, const glm::dvec3& w, uint32_t W, uint32_t H);
// The corners of `tri` on that map (texel coordinates).
std::array<glm::dvec2, 3> texelCorners(const reference::Triangle& tri, const glm::dmat4& worldToLight, uint32_t W, uint32_t H);

struct CompareStats {
    uint32_t compared = 0, excluded = 0, nonEmpty = 0;
};

// What the reference's rays met at one texel: the nearest and farthest depths with their tolerances
// and the weighted count of the leaves crossed.
struct TexelReference {
    uint32_t hits = 0;
    double zNear = 2, nearTolerance = 0, zFar = -2, farTolerance = 0, weight = 0;  // nothing met yet
    // One more leaf the ray crossed: at depth z (within `tolerance`), `leafWeight` of the count.
    void add(double z, double tolerance, double leafWeight) {
        if (z < zNear) zNear = z, nearTolerance = tolerance;
        if (z > zFar) zFar = z, farTolerance = tolerance;
        weight += leafWeight;
        ++hits;
    }
};
// A leaf's share of the weighted count, 1 - its transparency (`transparency` per leaf id - 1; empty: opaque).
inline double leafWeight(const std::vector<float>& transparency, uint32_t leafId) {
    return transparency.empty() ? 1.0 : 1.0 - double(transparency[leafId - 1]);
}
// One compared texel (RGBA floats: Zn, 1 - Zf, -, weighted count) against `r`: empty when no ray hit,
// else Zn, Zf and the count within their tolerances; counted in `stats`.
void expectTexel(const float* t, const TexelReference& r, uint32_t x, uint32_t y, CompareStats* stats);
// A column-major double matrix (LightCascade::worldToLightPrecise) as GLM's.
glm::dmat4 matrixOf(const double m[16]);

// What an encoding adds to the comparison (as test_light_pass.cpp states them): RGBA16F depths one step
// of the 10-bit mantissa (lavapipe truncates), the 16-bit UNORM depths half a step of 1/65535; counts
// of opaque leaves are whole and exact in every encoding.
struct EncodingSlack {
    double depthRelative = 0.0, depthAbsolute = 0.0;
};
EncodingSlack slackOf(LightMapEncoding encoding);

// One layer (RGBA floats per texel) against `scene` through `matrix` (column-major world -> light
// clip, double). `transparency` per leaf id - 1 (empty: opaque); `slack` widens the depth tolerances.
CompareStats compareLayer(const reference::InstancedScene& scene, const std::vector<float>& transparency, const double matrix[16],
                          VkExtent2D extent, const std::vector<float>& texels, const EncodingSlack& slack = {});
// Every layer of `pass` (read back into `layers`) against `mesh` placed by `transforms`, with the
// slack of the pass's encoding; each layer must have at least `minNonEmpty` non-empty texels compared.
void compareAllLayers(const LeafMesh& mesh, const std::vector<reference::Transform34>& transforms, LightPass* pass,
                      const std::vector<std::vector<float>>& layers, uint32_t minNonEmpty = 1);
// The single-tree helper's one map (recorded with a transfer-source consumer, read back here) the same
// way, through its lightMapInfo matrix.
void compareSingleTreeMap(const LeafMesh& mesh, const std::vector<reference::Transform34>& transforms,
                          const SingleTreeLightPass* pass, uint32_t minNonEmpty = 1);

// Every texel ray of a spot or point layer (`rayOf(x, y)`: the unit direction from the light through
// texel (x, y)) against `scene`: what the map must hold (distances normalised to [nearDistance,
// light.range]), texel rays passing within the vertex snap of a leaf edge excluded. texelAngle: the
// layer's largest texel as an angle (the exclusion and the depth slope scale with it).
CompareStats compareTexelRays(const reference::InstancedScene& scene, const std::vector<float>& transparency, const LightDesc& light,
                              double nearDistance, double texelAngle, VkExtent2D extent, const std::vector<float>& texels,
                              const std::function<glm::dvec3(uint32_t, uint32_t)>& rayOf);

}  // namespace canopy::test
