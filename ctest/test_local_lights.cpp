// Spot and point light maps (createInstancedLightPass with LightType::Spot / Point,
// recordLightPassFrame) against the independent CPU reference ctest/reference/local_light_rays.h:
// for every texel centre of every layer, the ray from the light through it (a spot's perspective
// layer inverted in double from the matrix lightCascadesInfo returns; a point light's cube faces from
// the Vulkan spec's face table alone) gives the nearest and farthest leaf as linear distance
// normalised to [near, range] and the opacity-weighted count; texel centres within the rasteriser's
// vertex snap of a leaf edge (as an angle seen from the light) are excluded. Plus analytic cases (one
// leaf square in front of a spot; a point light inside a closed sphere of leaves: every direction
// counts exactly one), a light inside the crown and on a leaf, the refusals (range 0, cones 0 and
// beyond kMaxSpotConeDegrees, 180 degrees, near >= range, a frame of another type), and memory.
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "local_light_rays.h"
#include "pass_fixtures.h"
#include "test_host.h"

using namespace canopy;
using reference::kIdentityTransform;
using reference::Transform34;
using test::cpuDraw;
using test::kTransferConsumer;
using test::makeFoliageMesh;

// The tests that need a context on the test host (skipped without a device).
class LocalLights : public test::ContextTest {};

namespace {

test::LightPassPtr makePass(Context* context, LightType type, uint32_t size, uint32_t maxInstances = 4) {
    InstancedLightPassDesc desc;
    desc.width = desc.height = size;
    desc.lightType = type;
    desc.maxInstances = maxInstances;
    desc.framesInFlight = 1;
    return test::makeInstancedPass(context, desc);
}

// A crown of `count` random leaves (half sizes 0.08 to 0.2, mixed transparency) as a mesh, and a pass
// for lights of `type` with `size`^2 layers.
struct CrownSetUp {
    test::LeafMesh leaves;
    test::FoliageMeshPtr mesh;
    test::LightPassPtr pass;
};
CrownSetUp crownSetUp(Context* context, uint32_t count, uint32_t seed, float radius, LightType type, uint32_t size) {
    CrownSetUp s{test::crownLeaves(count, seed, radius, 0.08f, 0.2f, true), nullptr, nullptr};
    s.mesh = makeFoliageMesh(context, s.leaves);
    s.pass = makePass(context, type, size);
    return s;
}

LightDesc spotAt(glm::vec3 position, glm::vec3 direction, float range, float outerDegrees) {
    LightDesc light;
    light.type = LightType::Spot;
    for (int k = 0; k < 3; ++k) light.position[k] = position[k], light.direction[k] = direction[k];
    light.range = range;
    light.outerConeDegrees = outerDegrees;
    light.innerConeDegrees = 0.8f * outerDegrees;
    return light;
}

LightDesc pointAt(glm::vec3 position, float range) {
    LightDesc light;
    light.type = LightType::Point;
    for (int k = 0; k < 3; ++k) light.position[k] = position[k];
    light.range = range;
    return light;
}

LightPassFrame frameOf(const LightDesc& light, const FoliageDraw* draws, uint32_t drawCount) {
    LightPassFrame frame;
    frame.light = light;
    frame.draws = draws;
    frame.drawCount = drawCount;
    frame.consumer = kTransferConsumer;
    return frame;
}


using LayerStats = test::CompareStats;
using test::compareTexelRays;

// Every layer of a spot or point pass against the reference.
std::vector<LayerStats> compareLocalPass(LightPass* pass, const LightDesc& light, const test::LeafMesh& mesh,
                                         const std::vector<Transform34>& transforms, const std::vector<std::vector<float>>& layers) {
    const reference::InstancedScene scene(mesh.positions, mesh.indices, mesh.leafIds, transforms);
    const LightCascadesInfo info = lightCascadesInfo(pass);
    const double nearDistance = info.shading.local[3];
    EXPECT_GT(nearDistance, 0.0);
    const glm::dvec3 origin(light.position[0], light.position[1], light.position[2]);
    std::vector<LayerStats> out;
    const VkExtent2D extent = info.extent;
    if (light.type == LightType::Spot) {
        const glm::dmat4 m = test::matrixOf(info.cascades[0].worldToLightPrecise);
        const double texelAngle = 2.0 * std::tan(double(light.outerConeDegrees) * M_PI / 180.0) / extent.width;
        out.push_back(compareTexelRays(scene, mesh.transparency, light, nearDistance, texelAngle, extent, layers[0],
                                       [&](uint32_t x, uint32_t y) {
                                           return reference::perspectiveTexelDirection(m, origin, x, y, extent.width, extent.height);
                                       }));
        return out;
    }
    for (uint32_t face = 0; face < 6; ++face)
        out.push_back(compareTexelRays(scene, mesh.transparency, light, nearDistance, 2.0 / extent.width, extent, layers[face],
                                       [&](uint32_t x, uint32_t y) { return reference::cubeTexelDirection(face, x, y, extent.width); }));
    return out;
}

// A closed sphere of opaque leaves (a UV sphere: every vertex at `radius` from `centre`, triangles
// sharing their edges exactly), one leaf per quad; `transparency` for all.
test::LeafMesh sphereOfLeaves(glm::dvec3 centre, double radius, uint32_t rings, uint32_t segments, float transparency,
                              uint32_t firstLeaf = 1) {
    test::LeafMesh m;
    std::vector<uint32_t> ids;
    auto at = [&](uint32_t ring, uint32_t seg) {
        const double theta = M_PI * double(ring) / rings, phi = 2.0 * M_PI * double(seg % segments) / segments;
        return centre + radius * glm::dvec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    };
    uint32_t leaf = firstLeaf;
    for (uint32_t r = 0; r < rings; ++r)
        for (uint32_t s = 0; s < segments; ++s, ++leaf) {
            // Shared vertices are recomputed identically, so neighbouring triangles meet exactly.
            const uint32_t a = m.vertex(at(r, s), leaf), b = m.vertex(at(r + 1, s), leaf), c = m.vertex(at(r + 1, s + 1), leaf),
                           d = m.vertex(at(r, s + 1), leaf);
            if (r > 0) m.indices.insert(m.indices.end(), {a, b, d});
            if (r + 1 < rings) m.indices.insert(m.indices.end(), {b, c, d});
            m.transparency.push_back(transparency);
        }
    m.leafCount = leaf - firstLeaf;
    return m;
}

void append(test::LeafMesh* to, const test::LeafMesh& from) {
    const uint32_t base = uint32_t(to->positions.size() / 3), leafBase = to->leafCount;
    to->positions.insert(to->positions.end(), from.positions.begin(), from.positions.end());
    to->texcoords.insert(to->texcoords.end(), from.texcoords.begin(), from.texcoords.end());
    to->maskLayers.insert(to->maskLayers.end(), from.maskLayers.begin(), from.maskLayers.end());
    for (uint32_t id : from.leafIds) to->leafIds.push_back(id + leafBase);
    for (uint32_t i : from.indices) to->indices.push_back(i + base);
    to->transparency.insert(to->transparency.end(), from.transparency.begin(), from.transparency.end());
    to->leafCount += from.leafCount;
}

std::string joinedMessages() {
    std::string all;
    for (const std::string& m : test::canopyMessages()) all += m + "\n";
    return all;
}

}  // namespace

// ---- against the ray reference ----

TEST_F(LocalLights, SpotMapMatchesTheTexelRays) {
    const CrownSetUp set = crownSetUp(context.get(), 120, 21, 1.2f, LightType::Spot, 48);
    ASSERT_TRUE(set.mesh && set.pass);
    // Two crowns, the light below-side of them, looking up at the first.
    const std::vector<Transform34> transforms = {reference::trsTransform(0.3, glm::dvec3(1.0), {0.0, 3.0, 0.0}),
                                                 reference::trsTransform(1.1, glm::dvec3(0.8, 1.2, 0.9), {1.5, 4.5, 0.5})};
    const FoliageDraw draw = cpuDraw(set.mesh.get(), transforms);
    const LightDesc light = spotAt({-1.5f, 0.2f, 0.4f}, glm::normalize(glm::vec3(0.5f, 1.f, -0.1f)), 9.f, 40.f);
    const std::vector<std::vector<float>> layers = test::renderFrame(set.pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 1u);
    const std::vector<LayerStats> stats = compareLocalPass(set.pass.get(), light, set.leaves, transforms, layers);
    EXPECT_GT(stats[0].nonEmpty, 200u);
    const LightCascadesInfo info = lightCascadesInfo(set.pass.get());
    EXPECT_EQ(info.cascadeCount, 1u);
    EXPECT_EQ(info.shading.selection[3], float(LightType::Spot));
    EXPECT_FLOAT_EQ(info.shading.localRange[1], 9.f);
    EXPECT_NEAR(info.shading.localRange[2], std::cos(40.0 * M_PI / 180.0), 1e-6);
}

TEST_F(LocalLights, PointMapMatchesTheTexelRaysOnEveryFace) {
    const CrownSetUp set = crownSetUp(context.get(), 150, 33, 1.5f, LightType::Point, 32);
    ASSERT_TRUE(set.mesh && set.pass);
    // The light inside the crown's bounds (off its centre), a second crown beside it.
    const std::vector<Transform34> transforms = {reference::trsTransform(0.0, glm::dvec3(1.0), {0.0, 2.0, 0.0}),
                                                 reference::trsTransform(2.0, glm::dvec3(1.0), {3.2, 2.5, 0.0})};
    const FoliageDraw draw = cpuDraw(set.mesh.get(), transforms);
    const LightDesc light = pointAt({0.3f, 2.2f, -0.2f}, 8.f);
    const std::vector<std::vector<float>> layers = test::renderFrame(set.pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 6u);
    const std::vector<LayerStats> stats = compareLocalPass(set.pass.get(), light, set.leaves, transforms, layers);
    for (uint32_t f = 0; f < 6; ++f) EXPECT_GT(stats[f].nonEmpty, 50u) << "face " << f;
    EXPECT_EQ(lightCascadesInfo(set.pass.get()).cascadeCount, 6u);
    EXPECT_EQ(lightCascadesInfo(set.pass.get()).shading.selection[3], float(LightType::Point));
}

// Per-face culling: each face draws only the crowns its pyramid reaches, and a crown beyond the
// range is drawn nowhere; the map still holds every texel ray (against the reference, every face).
TEST_F(LocalLights, PointFacesDrawOnlyTheCrownsTheyReach) {
    const CrownSetUp set = crownSetUp(context.get(), 80, 41, 1.0f, LightType::Point, 32);
    ASSERT_TRUE(set.mesh && set.pass);
    // Crowns of radius ~1.2 (unrotated: tight boxes) on the +X and -Z axes, 4 m from the light; one 20 m away, beyond the range.
    const std::vector<Transform34> transforms = {reference::trsTransform(0.0, glm::dvec3(1.0), {4.0, 1.0, 0.0}),
                                                 reference::trsTransform(0.0, glm::dvec3(1.0), {0.0, 1.0, -4.0}),
                                                 reference::trsTransform(0.0, glm::dvec3(1.0), {20.0, 1.0, 0.0})};
    const FoliageDraw draw = cpuDraw(set.mesh.get(), transforms);
    const LightDesc light = pointAt({0.f, 1.f, 0.f}, 8.f);
    const std::vector<std::vector<float>> layers = test::renderFrame(set.pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 6u);
    const std::vector<LayerStats> stats = compareLocalPass(set.pass.get(), light, set.leaves, transforms, layers);
    EXPECT_GT(stats[0].nonEmpty, 20u) << "+X holds the first crown";
    EXPECT_GT(stats[5].nonEmpty, 20u) << "-Z holds the second";
    const LightCascadesInfo info = lightCascadesInfo(set.pass.get());
    const uint32_t expected[6] = {1, 0, 0, 0, 0, 1};  // +X, -X, +Y, -Y, +Z, -Z
    for (uint32_t f = 0; f < 6; ++f) EXPECT_EQ(info.cascades[f].instancesDrawn, expected[f]) << "face " << f;
}

// ---- analytic ----

// One opaque square leaf of half size h at distance D on a spot's axis (straight down), its edges
// along the spot basis (x, z): exactly the texels whose centre ray crosses it, |ndc| < h / (D tan
// outer) on both axes, hold count 1 and Zn = Zf = D sqrt(1 + tan^2 x + tan^2 y) normalised.
TEST_F(LocalLights, OneLeafInFrontOfASpot) {
    const double D = 2.0, h = 0.43, range = 5.0;
    test::LeafMesh leaf;
    leaf.quad({-h, -D, -h}, {h, -D, -h}, {h, -D, h}, {-h, -D, h}, 1);
    leaf.transparency = {0.f};
    leaf.leafCount = 1;
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaf);
    const uint32_t S = 40;
    test::LightPassPtr pass = makePass(context.get(), LightType::Spot, S);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> identity = {kIdentityTransform};
    const FoliageDraw draw = cpuDraw(mesh.get(), identity);
    const float outer = 30.f;
    LightDesc light = spotAt({0.f, 0.f, 0.f}, {0.f, -1.f, 0.f}, float(range), outer);
    light.nearDistance = 0.5f;
    const std::vector<std::vector<float>> layers = test::renderFrame(pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 1u);
    const double tanOuter = std::tan(double(outer) * M_PI / 180.0), k = h / (D * tanOuter);
    uint32_t covered = 0, expected = 0, wrong = 0;
    for (uint32_t y = 0; y < S; ++y)
        for (uint32_t x = 0; x < S; ++x) {
            const double cx = (2.0 * x + 1.0) / S - 1.0, cy = (2.0 * y + 1.0) / S - 1.0;
            const bool inside = std::abs(cx) < k && std::abs(cy) < k;
            const float* t = &layers[0][4 * (y * S + x)];
            expected += inside;
            covered += !test::isEmptyTexel(t);
            if (!inside) {
                wrong += !test::isEmptyTexel(t);
                continue;
            }
            const double tx = cx * tanOuter, ty = cy * tanOuter;
            const double z = (D * std::sqrt(1.0 + tx * tx + ty * ty) - 0.5) / (range - 0.5);
            EXPECT_NEAR(t[0], z, 2e-6) << x << "," << y;
            EXPECT_NEAR(1.0 - t[1], z, 2e-6) << x << "," << y;
            EXPECT_EQ(t[3], 1.f) << x << "," << y;
        }
    EXPECT_EQ(wrong, 0u);
    EXPECT_EQ(covered, expected);
    EXPECT_GT(expected, 100u);
}

// A point light at the centre of two closed concentric spheres of leaves (opaque at R, transparency
// 0.5 at 2R): every texel of every face counts exactly 1 + 0.5 (the rasteriser's shared-edge rule
// gives each texel centre to exactly one triangle of each sphere), Zn between R cos(facet) and R,
// Zf between 2R cos(facet) and 2R.
TEST_F(LocalLights, PointLightInsideSpheresCountsTheSameEveryWay) {
    const glm::dvec3 centre(0.5, 1.0, -0.25);
    const double R = 1.0, range = 3.0;
    const uint32_t rings = 24, segments = 48;
    test::LeafMesh spheres = sphereOfLeaves(centre, R, rings, segments, 0.f);
    append(&spheres, sphereOfLeaves(centre, 2.0 * R, rings, segments, 0.5f));
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), spheres);
    test::LightPassPtr pass = makePass(context.get(), LightType::Point, 24);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> identity = {kIdentityTransform};
    const FoliageDraw draw = cpuDraw(mesh.get(), identity);
    LightDesc light = pointAt(glm::vec3(centre), float(range));
    light.nearDistance = 0.25f;
    const std::vector<std::vector<float>> layers = test::renderFrame(pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 6u);
    // The flat facets' nearest point to the centre: at most half a facet's angular size off a vertex.
    const double facet = std::cos(M_PI / rings) * std::cos(M_PI / segments) * 0.999;
    auto depth = [&](double d) { return (d - 0.25) / (range - 0.25); };
    uint32_t texels = 0, miscounted = 0;
    for (uint32_t f = 0; f < 6; ++f)
        for (size_t i = 0; i < layers[f].size() / 4; ++i, ++texels) {
            const float* t = &layers[f][4 * i];
            if (t[3] != 1.5f) {
                ++miscounted;
                continue;
            }
            EXPECT_GE(t[0], depth(R * facet) - 1e-6);
            EXPECT_LE(t[0], depth(R) + 1e-6);
            EXPECT_GE(1.0 - t[1], depth(2.0 * R * facet) - 1e-6);
            EXPECT_LE(1.0 - t[1], depth(2.0 * R) + 1e-6);
        }
    EXPECT_EQ(miscounted, 0u) << "of " << texels << " texels";
}

// ---- the light among the leaves ----

// A leaf through the light's own position: the parts nearer than nearDistance are not in the map,
// the rest is, and nothing is NaN.
TEST_F(LocalLights, LightOnALeaf) {
    test::LeafMesh leaf;
    // A vertical leaf in the plane z = 0 through the light at the origin, and one leaf above it.
    leaf.quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}, 1);
    leaf.quad({-0.5, 1.5, -0.5}, {0.5, 1.5, -0.5}, {0.5, 1.5, 0.5}, {-0.5, 1.5, 0.5}, 2);
    leaf.transparency = {0.f, 0.f};
    leaf.leafCount = 2;
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaf);
    test::LightPassPtr pass = makePass(context.get(), LightType::Point, 16);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> identity = {kIdentityTransform};
    const FoliageDraw draw = cpuDraw(mesh.get(), identity);
    const LightDesc light = pointAt({0.f, 0.f, 0.f}, 4.f);
    const std::vector<std::vector<float>> layers = test::renderFrame(pass.get(), frameOf(light, &draw, 1));
    ASSERT_EQ(layers.size(), 6u);
    uint32_t nonEmpty = 0;
    for (const std::vector<float>& layer : layers)
        for (size_t i = 0; i < layer.size() / 4; ++i) {
            const float* t = &layer[4 * i];
            for (int c2 = 0; c2 < 4; ++c2) ASSERT_TRUE(std::isfinite(t[c2]));
            if (test::isEmptyTexel(t)) continue;
            ++nonEmpty;
            EXPECT_GE(t[0], 0.f);
            EXPECT_LE(1.f - t[1], 1.f);
        }
    // +Y sees the upper leaf (1.5 up), every face but +-Z sees the edge-on leaf only along a line.
    EXPECT_GT(nonEmpty, 20u);
    const std::vector<LayerStats> stats = compareLocalPass(pass.get(), light, leaf, identity, layers);
    EXPECT_GT(stats[2].nonEmpty, 10u);
}

// ---- refusals ----

TEST_F(LocalLights, RefusesBadLightsByName) {
    const test::LeafMesh leaves = test::crownLeaves(10, 6, 1.f, 0.1f, 0.2f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr spot = makePass(context.get(), LightType::Spot, 16);
    test::LightPassPtr point = makePass(context.get(), LightType::Point, 16);
    ASSERT_TRUE(mesh && spot && point);
    const std::vector<Transform34> identity = {kIdentityTransform};
    const FoliageDraw draw = cpuDraw(mesh.get(), identity);
    host::VulkanHost* h = test::testHost();
    auto refused = [&](LightPass* pass, const LightDesc& light, const char* needle) {
        test::clearCanopyMessages();
        Result r = Result::Success;
        EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass, cmd, frameOf(light, &draw, 1)); }),
                  VK_SUCCESS);
        EXPECT_EQ(r, Result::InvalidArgument) << needle;
        EXPECT_NE(joinedMessages().find(needle), std::string::npos) << "no message names '" << needle << "': " << joinedMessages();
        EXPECT_EQ(lightCascadesInfo(pass).layout, VK_IMAGE_LAYOUT_UNDEFINED) << "a refused frame recorded something";
    };
    const LightDesc goodSpot = spotAt({0.f, 3.f, 0.f}, {0.f, -1.f, 0.f}, 6.f, 45.f);
    LightDesc l = goodSpot;
    l.range = 0.f;
    refused(spot.get(), l, "light.range 0 must be finite and greater than 0");
    l = goodSpot;
    l.outerConeDegrees = 0.f;
    refused(spot.get(), l, "outerConeDegrees 0 must be in (0, 80]");
    l.outerConeDegrees = 80.5f;
    refused(spot.get(), l, "use a point light");
    l.outerConeDegrees = 180.f;
    refused(spot.get(), l, "outerConeDegrees 180");
    l = goodSpot;
    l.innerConeDegrees = 50.f;
    refused(spot.get(), l, "innerConeDegrees 50");
    l = goodSpot;
    l.nearDistance = 6.f;
    refused(spot.get(), l, "greater than 0 and than nearDistance 6");
    l = goodSpot;
    l.position[1] = std::nanf("");
    refused(spot.get(), l, "light.position");
    l = goodSpot;
    l.direction[0] = l.direction[1] = l.direction[2] = 0.f;
    refused(spot.get(), l, "light direction");
    LightDesc p = pointAt({0.f, 1.f, 0.f}, 0.f);
    refused(point.get(), p, "light.range 0");
    p.range = std::numeric_limits<float>::infinity();
    refused(point.get(), p, "light.range inf");
    refused(point.get(), goodSpot, "is not the pass's light type 2");
    LightDesc sun;
    refused(spot.get(), sun, "is not the pass's light type 1");
    // A point light ignores its direction (zero is fine) and the cone fields.
    p = pointAt({0.f, 1.f, 0.f}, 5.f);
    p.direction[0] = p.direction[1] = p.direction[2] = 0.f;
    p.outerConeDegrees = 0.f;
    Result r = Result::InvalidArgument;
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(point.get(), cmd, frameOf(p, &draw, 1)); }),
              VK_SUCCESS);
    EXPECT_EQ(r, Result::Success) << joinedMessages();

    InstancedLightPassDesc desc;
    desc.lightType = static_cast<LightType>(3);
    LightPass* raw = nullptr;
    test::clearCanopyMessages();
    EXPECT_EQ(createInstancedLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    EXPECT_NE(joinedMessages().find("lightType 3"), std::string::npos) << joinedMessages();
    EXPECT_EQ(raw, nullptr);
}

// ---- memory: the layers by type ----

TEST_F(LocalLights, MemoryCountsTheLayersOfEachType) {
    auto mapBytes = [&](LightType type, uint32_t cascades) {
        InstancedLightPassDesc desc;
        desc.width = desc.height = 64;
        desc.lightType = type;
        desc.cascadeCount = cascades;
        desc.maxInstances = 10;
        desc.framesInFlight = 1;
        MemoryReport report{};
        EXPECT_EQ(queryInstancedLightPassMemory(context.get(), desc, &report), Result::Success);
        VkDeviceSize bytes = 0;
        for (uint32_t i = 0; i < report.count; ++i)
            if (std::string(report.entries[i].name) == "light_pass.light_map") bytes = report.entries[i].bytes;
        EXPECT_EQ(report.bytesPerInstance, VkDeviceSize(type == LightType::Point ? 6 : 1) * 48u);
        return bytes;
    };
    const VkDeviceSize one = mapBytes(LightType::Directional, 1);
    EXPECT_GE(one, 64u * 64u * 16u);
    EXPECT_EQ(mapBytes(LightType::Spot, 3), one) << "a spot has one layer whatever cascadeCount says";
    EXPECT_GE(mapBytes(LightType::Point, 3), 6 * 64u * 64u * 16u) << "a point light has six";
}
