// The light-map comparison of the instanced light-pass tests (light_map_compare.h).
#include "light_map_compare.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "gpu_helpers.h"
#include "test_host.h"

namespace canopy::test {

using reference::Transform34;

std::vector<std::vector<float>> renderFrame(LightPass* pass, const LightPassFrame& frame) {
    host::VulkanHost* h = testHost();
    Result r = Result::VulkanError;
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass, cmd, frame); }), VK_SUCCESS);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    return readLayers(pass);
}

std::vector<std::vector<float>> readLayers(const LightPass* pass) {
    const LightCascadesInfo info = lightCascadesInfo(pass);
    std::vector<std::vector<float>> layers;
    for (uint32_t c = 0; c < info.cascadeCount; ++c) layers.push_back(readEncodedLayer(*testHost(), encodedMapOf(info), c));
    return layers;
}

EncodingSlack slackOf(LightMapEncoding encoding) {
    EncodingSlack slack;
    if (encoding == LightMapEncoding::Rgba16f) slack = {std::ldexp(1.0, -10), std::ldexp(1.0, -25)};
    if (encoding == LightMapEncoding::Rgba16Unorm || encoding == LightMapEncoding::Rg16UnormStencil) slack.depthAbsolute = 0.5 / 65535.0;
    return slack;
}

glm::dmat4 matrixOf(const double m[16]) {
    glm::dmat4 out;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) out[c][r] = m[4 * c + r];
    return out;
}

void expectTexel(const float* t, const TexelReference& r, uint32_t x, uint32_t y, CompareStats* stats) {
    ++stats->compared;
    if (r.hits == 0) {
        EXPECT_TRUE(isEmptyTexel(t)) << "texel " << x << "," << y << " should be empty: " << t[0] << " " << t[1] << " " << t[3];
        return;
    }
    ++stats->nonEmpty;
    EXPECT_NEAR(t[0], r.zNear, r.nearTolerance) << "Zn at texel " << x << "," << y;
    EXPECT_NEAR(1.0 - double(t[1]), r.zFar, r.farTolerance) << "Zf at texel " << x << "," << y;
    EXPECT_NEAR(t[3], r.weight, 1e-6 * r.hits + 1e-6) << "weighted count at texel " << x << "," << y;
}

double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
    const glm::dvec2 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double s = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + s * ab));
}

bool nearTriangleEdge(glm::dvec2 p, std::span<const glm::dvec2, 3> corners, double distance) {
    for (int e = 0; e < 3; ++e)
        if (segmentDistance(p, corners[e], corners[(e + 1) % 3]) < distance) return true;
    return false;
}

glm::dvec3 toTexel(const glm::dmat4& worldToLight, const glm::dvec3& w, uint32_t W, uint32_t H) {
    const glm::dvec4 c = worldToLight * glm::dvec4(w, 1.0);
    return glm::dvec3((c.x + 1.0) * 0.5 * W, (c.y + 1.0) * 0.5 * H, c.z);
}

std::array<glm::dvec2, 3> texelCorners(const reference::Triangle& tri, const glm::dmat4& worldToLight, uint32_t W, uint32_t H) {
    return {glm::dvec2(toTexel(worldToLight, tri.a, W, H)), glm::dvec2(toTexel(worldToLight, tri.b, W, H)),
            glm::dvec2(toTexel(worldToLight, tri.c, W, H))};
}

// One layer against the reference at every texel centre, through the cascade's matrix in double
// (LightCascade::worldToLightPrecise). `transparency` per leaf (empty: opaque). Excluded: centres
// within the rasteriser's vertex snap (2^-subPixelPrecisionBits texel) of a projected edge, widened
// by float rounding of light-clip coordinates of this magnitude.
CompareStats compareLayer(const reference::InstancedScene& scene, const std::vector<float>& transparency, const double matrix[16],
                          VkExtent2D extent, const std::vector<float>& texels, const EncodingSlack& slack) {
    const glm::dmat4 m = matrixOf(matrix);
    const glm::dmat4 inv = glm::inverse(m);
    const uint32_t W = extent.width, H = extent.height;
    const double snap = std::max(1e-4, std::ldexp(1.0, -int(testHost()->properties().limits.subPixelPrecisionBits)));
    const glm::dvec3 direction = glm::dvec3(inv * glm::dvec4(0, 0, 1, 0));
    const double texelWorld = std::max(glm::length(glm::dvec3(inv * glm::dvec4(2.0 / W, 0, 0, 0))),
                                       glm::length(glm::dvec3(inv * glm::dvec4(0, 2.0 / H, 0, 0))));
    const auto texel = [&](const glm::dvec3& w) { return toTexel(m, w, W, H); };
    CompareStats stats;
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            const glm::dvec2 centre(x + 0.5, y + 0.5);
            const glm::dvec3 origin = glm::dvec3(inv * glm::dvec4(-1.0 + (2.0 * x + 1.0) / W, -1.0 + (2.0 * y + 1.0) / H, -0.5, 1.0));
            // The GPU computes light clip coordinates (|x|, |y| <= ~2 where drawn) in float.
            const double roundXY = std::ldexp(4.0, -23) * 0.5 * std::max(W, H), roundZ = std::ldexp(4.0, -23);
            const double exclusion = snap + roundXY;
            bool nearEdge = false;
            TexelReference r;
            reference::Hit hit;
            for (uint32_t i : scene.candidates(origin, direction, 2.0 * texelWorld)) {
                for (size_t t = 0; t < scene.trianglesPerInstance(); ++t) {
                    const reference::Triangle& tri = scene.triangle(i, t);
                    const glm::dvec3 a = texel(tri.a), b = texel(tri.b), c = texel(tri.c);
                    for (int e = 0; e < 3 && !nearEdge; ++e) {
                        const glm::dvec3* p[3] = {&a, &b, &c};
                        nearEdge = segmentDistance(centre, glm::dvec2(*p[e]), glm::dvec2(*p[(e + 1) % 3])) < exclusion;
                    }
                    if (!reference::intersect(origin, direction, tri, &hit)) continue;
                    // Depth tolerance: float interpolation, the snap times the triangle's depth slope, matrix rounding.
                    const glm::dvec2 e1 = glm::dvec2(b) - glm::dvec2(a), e2 = glm::dvec2(c) - glm::dvec2(a);
                    const double det = e1.x * e2.y - e1.y * e2.x;
                    double slope = 0.0;
                    if (det != 0.0)
                        slope = std::abs(((b.z - a.z) * e2.y - (c.z - a.z) * e1.y) / det) +
                                std::abs(((c.z - a.z) * e1.x - (b.z - a.z) * e2.x) / det);
                    r.add(-0.5 + hit.t, 1e-5 + 2.0 * exclusion * slope + roundZ, leafWeight(transparency, tri.leafId));
                }
            }
            if (nearEdge) {
                ++stats.excluded;
                continue;
            }
            r.nearTolerance += slack.depthAbsolute + slack.depthRelative * std::abs(r.zNear);
            r.farTolerance += slack.depthAbsolute + slack.depthRelative * std::abs(1.0 - r.zFar);
            expectTexel(&texels[4 * (size_t(y) * W + x)], r, x, y, &stats);
        }
    EXPECT_LE(stats.excluded, W * H / 20 + 2) << "too many texel centres near an edge to call the comparison exact";
    return stats;
}

void compareAllLayers(const LeafMesh& mesh, const std::vector<Transform34>& transforms, LightPass* pass,
                      const std::vector<std::vector<float>>& layers, uint32_t minNonEmpty) {
    const reference::InstancedScene scene(mesh.positions, mesh.indices, mesh.leafIds, transforms);
    const LightCascadesInfo info = lightCascadesInfo(pass);
    for (uint32_t c = 0; c < info.cascadeCount; ++c) {
        SCOPED_TRACE(testing::Message() << "cascade " << c);
        const CompareStats s = compareLayer(scene, mesh.transparency, info.cascades[c].worldToLightPrecise, info.extent, layers[c],
                                            slackOf(info.encoding));
        std::printf("cascade %u: texel %.4g, %u instances drawn in %u draws, %u texels compared, %u non-empty, %u excluded\n", c,
                    double(info.cascades[c].texelSize), info.cascades[c].instancesDrawn, info.cascades[c].drawsRecorded, s.compared,
                    s.nonEmpty, s.excluded);
        EXPECT_GE(s.nonEmpty, minNonEmpty);
    }
}

void compareSingleTreeMap(const LeafMesh& mesh, const std::vector<Transform34>& transforms, const SingleTreeLightPass* pass,
                          uint32_t minNonEmpty) {
    const reference::InstancedScene scene(mesh.positions, mesh.indices, mesh.leafIds, transforms);
    const LightMapInfo info = lightMapInfo(pass);
    double matrix[16];
    for (int k = 0; k < 16; ++k) matrix[k] = double(info.worldToLight[k]);
    const CompareStats s =
        compareLayer(scene, mesh.transparency, matrix, info.extent, readLightMap(*testHost(), info), slackOf(info.encoding));
    std::printf("single-tree map: %u texels compared, %u non-empty, %u excluded\n", s.compared, s.nonEmpty, s.excluded);
    EXPECT_GE(s.nonEmpty, minNonEmpty);
}

// Closest approach of the ray origin + s d (s > 0, d unit) to segment [a, b], as an angle seen
// from the origin (radians); a large value when the segment lies behind.
namespace {

double angleToSegment(const glm::dvec3& origin, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b) {
    double best = 1e9;
    for (int i = 0; i <= 64; ++i) {  // sampled: the exclusion only needs to be conservative
        const glm::dvec3 p = a + (b - a) * (double(i) / 64.0) - origin;
        const double s = glm::dot(p, d);
        if (s <= 0.0) continue;
        best = std::min(best, glm::length(p - s * d) / s);
    }
    const glm::dvec3 e = b - a;
    // Refine on the segment's closest point to the ray line.
    const glm::dvec3 w = a - origin;
    const double ee = glm::dot(e, e), ed = glm::dot(e, d), we = glm::dot(w, e), wd = glm::dot(w, d);
    const double denom = ee - ed * ed;
    if (denom > 1e-30) {
        const double u = std::clamp((ed * wd - we) / denom, 0.0, 1.0);
        const glm::dvec3 p = a + e * u - origin;
        const double s = glm::dot(p, d);
        if (s > 0.0) best = std::min(best, glm::length(p - s * d) / s);
    }
    return best;
}

using CompareStats = CompareStats;

}  // namespace

// One texel ray against the scene: what the map must hold, or "excluded" near a leaf edge.
// texelAngle: the layer's largest texel as an angle (the exclusion and the depth slope scale with it).
CompareStats compareTexelRays(const reference::InstancedScene& scene, const std::vector<float>& transparency, const LightDesc& light,
                            double nearDistance, double texelAngle, VkExtent2D extent, const std::vector<float>& texels,
                            const std::function<glm::dvec3(uint32_t, uint32_t)>& rayOf) {
    const glm::dvec3 origin(light.position[0], light.position[1], light.position[2]);
    const double range = light.range, scale = 1.0 / (range - nearDistance);
    const double snap = std::max(1e-4, std::ldexp(1.0, -int(testHost()->properties().limits.subPixelPrecisionBits)));
    const double exclusion = (snap + 4e-3) * texelAngle;  // the vertex snap plus float rounding of clip coordinates
    CompareStats stats;
    for (uint32_t y = 0; y < extent.height; ++y)
        for (uint32_t x = 0; x < extent.width; ++x) {
            const glm::dvec3 d = rayOf(x, y);
            bool nearEdge = false;
            TexelReference r;
            for (uint32_t i : scene.candidates(origin, d, 0.05 * range))
                for (size_t t = 0; t < scene.trianglesPerInstance(); ++t) {
                    const reference::Triangle& tri = scene.triangle(i, t);
                    const glm::dvec3* v[3] = {&tri.a, &tri.b, &tri.c};
                    for (int e = 0; e < 3 && !nearEdge; ++e) nearEdge = angleToSegment(origin, d, *v[e], *v[(e + 1) % 3]) < exclusion;
                    reference::Hit hit;
                    if (!reference::intersect(origin, d, tri, &hit) || hit.t < nearDistance || hit.t > range) continue;
                    const glm::dvec3 n = glm::normalize(glm::cross(tri.b - tri.a, tri.c - tri.a));
                    const double cosI = std::max(std::abs(glm::dot(n, d)), 0.05);
                    // Distance change across the snap, float interpolation of the light-relative position.
                    const double slope = hit.t * texelAngle * std::sqrt(1.0 - cosI * cosI) / cosI * scale;
                    r.add((hit.t - nearDistance) * scale, 2e-6 + 4e-6 * hit.t * scale + 2.0 * (snap + 4e-3) * slope,
                          leafWeight(transparency, tri.leafId));
                }
            if (nearEdge) {
                ++stats.excluded;
                continue;
            }
            expectTexel(&texels[4 * (size_t(y) * extent.width + x)], r, x, y, &stats);
        }
    EXPECT_LE(stats.excluded, extent.width * extent.height / 10 + 2) << "too many texel rays near an edge to call it exact";
    return stats;
}

}  // namespace canopy::test
