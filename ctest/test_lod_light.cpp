// Level of detail in the light pass (FoliageDraw::countWeightScale / leafGrowth / cascadeDetail,
// canopy/lod.h), against the independent ray reference (ctest/reference/instanced_scene.h):
//   * full detail through the LOD path is the map without LOD, bit for bit (translucent and opaque
//     meshes, CPU instances and cascades);
//   * the count weight conserves the count per texel: stacks of leaves along the light, one leaf of
//     each kept with the stack's weight, read the full map's count texel by texel (and the full map
//     matches the ray reference), with Zn / Zf inside the full map's;
//   * grown leaves are the leaves scaled about their centres on the CPU: the map matches the ray
//     reference of that geometry texel by texel (CPU arrays with cascades, host buffers);
//   * on the procedural tree the levels keep the map's integral of the weighted count and its
//     coverage (stated tolerances), and a per-cascade coarser level changes only its layer;
//   * a leaf present in shading but absent from the map reads a transmittance consistent with its
//     neighbours and with the exact ray cast (canopy_cascades.glsl evaluated on the GPU);
//   * refusals by name; stability: a tree at 0 m and at 1e5 m, a tree of one leaf.
#include <canopy/canopy.h>
#include <canopy/lod.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "gpu_helpers.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "test_host.h"

using namespace canopy;
using reference::Transform34;
using test::directionalFrame;
using test::kComputeSampledConsumer;
using test::kTransferConsumer;
using test::makeInstancedPass;

// The tests that need a context on the test host (skipped without a device).
class LodLight : public test::ContextTest {};

namespace {

// ---- passes and frames as the tests make them (and pass_fixtures.h) ----

scene::CanopyGeometry geometryOf(const test::LeafMesh& leaves) {
    scene::CanopyGeometry g;
    g.positions = leaves.positions;
    g.leafIds = leaves.leafIds;
    g.indices = leaves.indices;
    g.leafTransparency = leaves.transparency;
    g.leafCount = leaves.leafCount;
    return g;
}

scene::CanopyGeometry treeGeometry(uint32_t leaves, float transparency, uint32_t seed = 3) {
    scene::ProceduralTreeParams p;
    p.leafCount = leaves;
    p.seed = seed;
    p.ground = false;
    p.leafTransparency = transparency;
    return scene::buildCanopyGeometry(scene::makeProceduralTree(p), false);
}

test::FoliageMeshPtr makeMesh(Context* context, const scene::CanopyGeometry& g, bool leafGrowth) {
    FoliageMeshDesc desc;
    desc.arrays = g.geometry();
    desc.leafGrowth = leafGrowth;
    return test::makeFoliageMesh(context, desc);
}

FoliageDraw drawOf(const FoliageMesh* mesh, const std::vector<Transform34>& transforms, const scene::LodLevel* level = nullptr) {
    FoliageDraw draw = test::cpuDraw(mesh, transforms);
    if (level) {
        draw.indexCount = level->indexCount;
        draw.leafGrowth = level->leafGrowth;
        draw.countWeightScale = level->countWeightScale;
    }
    return draw;
}

CascadeCamera cameraLooking(glm::dvec3 eye, glm::dvec3 target, float shadowDistance) {
    CascadeCamera c;
    const glm::dvec3 forward = glm::normalize(target - eye);
    for (int k = 0; k < 3; ++k) c.position[k] = float(eye[k]), c.forward[k] = float(forward[k]);
    c.tanHalfFovY = 0.5f;
    c.aspect = 1.f;
    c.nearDistance = 0.2f;
    c.shadowDistance = shadowDistance;
    return c;
}

// Each vertex's leaf centre (the mean of the vertices of its leaf), object space, in double.
std::vector<glm::dvec3> vertexLeafCentres(const scene::CanopyGeometry& g) {
    std::vector<glm::dvec4> sum(size_t(g.leafCount) + 1, glm::dvec4(0.0));
    for (size_t v = 0; v < g.leafIds.size(); ++v)
        sum[g.leafIds[v]] += glm::dvec4(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2], 1.0);
    std::vector<glm::dvec3> out(g.leafIds.size());
    for (size_t v = 0; v < g.leafIds.size(); ++v) out[v] = glm::dvec3(sum[g.leafIds[v]]) / sum[g.leafIds[v]].w;
    return out;
}

// The geometry a draw with `growth` must rasterise, in world space (every instance placed, in double):
// each leaf scaled about its centre by `growth`. Leaf ids as in `g`; one identity instance draws it all.
struct WorldLeaves {
    std::vector<float> positions;
    std::vector<uint32_t> indices, leafIds;
};
WorldLeaves grownInWorld(const scene::CanopyGeometry& g, const std::vector<Transform34>& transforms, double growth) {
    const std::vector<glm::dvec3> centres = vertexLeafCentres(g);
    WorldLeaves out;
    for (const Transform34& t : transforms) {
        const uint32_t base = uint32_t(out.leafIds.size());
        for (size_t v = 0; v < g.leafIds.size(); ++v) {
            const glm::dvec3 p = reference::transformPoint(t, glm::dvec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]));
            const glm::dvec3 c = reference::transformPoint(t, centres[v]);
            const glm::dvec3 grown = c + growth * (p - c);
            for (int k = 0; k < 3; ++k) out.positions.push_back(float(grown[k]));
            out.leafIds.push_back(g.leafIds[v]);
        }
        for (uint32_t i : g.indices) out.indices.push_back(base + i);
    }
    return out;
}

const std::vector<Transform34> kIdentity = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};

// Per-leaf "transparency" whose 1 - t is the leaf's opacity times `weight` (what compareLayer expects).
std::vector<float> weightedTransparency(const scene::CanopyGeometry& g, float weight) {
    std::vector<float> out(g.leafCount);
    for (uint32_t l = 0; l < g.leafCount; ++l) out[l] = 1.f - (1.f - (g.leafTransparency.empty() ? 0.f : g.leafTransparency[l])) * weight;
    return out;
}

struct MapStats {
    double integral = 0;   // sum of the weighted count over the texels
    uint32_t covered = 0;  // non-empty texels
};
MapStats statsOf(const std::vector<float>& layer) {
    MapStats s;
    for (size_t i = 0; i < layer.size(); i += 4) {
        s.integral += layer[i + 3];
        s.covered += test::isEmptyTexel(&layer[i]) ? 0u : 1u;
    }
    return s;
}

// The relative mean absolute error of the weighted count summed over blocks of `block` x `block`
// texels, over the blocks the full map covers.
double blockError(const std::vector<float>& full, const std::vector<float>& lod, uint32_t size, uint32_t block) {
    double error = 0, total = 0;
    for (uint32_t by = 0; by < size; by += block)
        for (uint32_t bx = 0; bx < size; bx += block) {
            double a = 0, b = 0;
            for (uint32_t y = by; y < std::min(size, by + block); ++y)
                for (uint32_t x = bx; x < std::min(size, bx + block); ++x) {
                    a += full[4 * (size_t(y) * size + x) + 3];
                    b += lod[4 * (size_t(y) * size + x) + 3];
                }
            error += std::abs(a - b);
            total += a;
        }
    return total > 0 ? error / total : 0.0;
}

// The mean signed move of Zn and Zf (world units along the light) from map `a` to map `b`, over the
// texels both cover (their depth ranges may differ: each through its own matrix).
struct DepthDrift {
    double nearMetres = 0, farMetres = 0;
};
DepthDrift depthDrift(const LightCascadesInfo& infoA, const std::vector<float>& a, const LightCascadesInfo& infoB,
                      const std::vector<float>& b) {
    const double* ma = infoA.cascades[0].worldToLightPrecise;
    const double* mb = infoB.cascades[0].worldToLightPrecise;
    // Light clip z = row 2 . world + m[14]; the row's length converts z to world units.
    const double za = std::sqrt(ma[2] * ma[2] + ma[6] * ma[6] + ma[10] * ma[10]), zb = std::sqrt(mb[2] * mb[2] + mb[6] * mb[6] + mb[10] * mb[10]);
    DepthDrift d;
    uint32_t both = 0;
    for (size_t i = 0; i < a.size(); i += 4) {
        if (test::isEmptyTexel(&a[i]) || test::isEmptyTexel(&b[i])) continue;
        d.nearMetres += (b[i] - mb[14]) / zb - (a[i] - ma[14]) / za;
        d.farMetres += (1.0 - b[i + 1] - mb[14]) / zb - (1.0 - a[i + 1] - ma[14]) / za;
        ++both;
    }
    if (both > 0) d.nearMetres /= both, d.farMetres /= both;
    return d;
}

// Leaves of one kind (present in the map or absent from it) and how their transmittance reads.
struct LeafGroup {
    uint32_t count = 0, holes = 0;
    double sumT = 0, sumError = 0, sumSpread = 0;
    void add(double t, double exact, double neighbours, bool hole) {
        ++count, sumT += t, sumError += std::abs(t - exact), sumSpread += std::abs(t - neighbours), holes += hole ? 1u : 0u;
    }
    double error() const { return count ? sumError / count : 0.0; }
    double spread() const { return count ? sumSpread / count : 0.0; }
    double holeRate() const { return count ? double(holes) / count : 0.0; }
    std::string text() const {
        char line[160];
        std::snprintf(line, sizeof line, "%u leaves, mean T %.3f, T MAE %.4f, vs 4 nearest present %.4f, lit through holes %.4f", count,
                      count ? sumT / count : 0.0, error(), spread(), holeRate());
        return line;
    }
};

// World area of one texel of the single-map fit (the matrix rows span the window: 2 / (size x texel)).
double texelArea(const LightPass* pass, uint32_t size) {
    const LightCascadesInfo info = lightCascadesInfo(pass);
    const float* m = info.cascades[0].worldToLight;
    const double row0 = std::sqrt(double(m[0]) * m[0] + double(m[4]) * m[4] + double(m[8]) * m[8]);
    const double row1 = std::sqrt(double(m[1]) * m[1] + double(m[5]) * m[5] + double(m[9]) * m[9]);
    return (2.0 / (size * row0)) * (2.0 / (size * row1));
}

}  // namespace

// LOD at 100% (every index, growth 1, weight 1, the same level in every cascade) through a mesh made
// with leaf centres is the map of the plain mesh, bit for bit.
TEST_F(LodLight, FullDetailIsBitIdenticalToNoLod) {
    for (float transparency : {0.3f, 0.f}) {
        SCOPED_TRACE(testing::Message() << "transparency " << transparency);
        scene::CanopyGeometry g = treeGeometry(600, transparency);
        const scene::FoliageLod lod = scene::orderFoliageForLod(g);
        test::FoliageMeshPtr plain = makeMesh(context.get(), g, false), withLod = makeMesh(context.get(), g, true);
        test::LightPassPtr pass = makeInstancedPass(context.get(), 64, 3, 8);
        ASSERT_TRUE(plain && withLod && pass);
        const std::vector<Transform34> transforms = {reference::trsTransform(0.3, glm::dvec3(1.0), {0.0, 0.0, 6.0}),
                                                     reference::trsTransform(2.1, glm::dvec3(0.9), {4.0, 0.0, 9.0}),
                                                     reference::trsTransform(-1.0, glm::dvec3(1.2), {-5.0, 0.0, 14.0})};
        const CascadeCamera camera = cameraLooking({0.0, 1.7, 0.0}, {0.0, 3.0, 8.0}, 30.f);
        const scene::LodLevel full = scene::lodLevel(lod, lod.leafCount);
        const FoliageDetail perCascade[3] = {{full.indexCount, full.countWeightScale, full.leafGrowth},
                                             {full.indexCount, full.countWeightScale, full.leafGrowth},
                                             {full.indexCount, full.countWeightScale, full.leafGrowth}};
        const FoliageDraw reference = drawOf(plain.get(), transforms);
        FoliageDraw lodDraw = drawOf(withLod.get(), transforms, &full);
        const auto expected = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &reference, 1));
        const auto actual = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &lodDraw, 1));
        lodDraw.cascadeDetail = perCascade;
        const auto actualPerCascade = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &lodDraw, 1));
        ASSERT_EQ(expected.size(), 3u);
        for (size_t c = 0; c < 3; ++c) {
            EXPECT_GT(statsOf(expected[c]).covered, 20u) << "layer " << c;
            EXPECT_EQ(std::memcmp(expected[c].data(), actual[c].data(), expected[c].size() * 4), 0) << "layer " << c;
            EXPECT_EQ(std::memcmp(expected[c].data(), actualPerCascade[c].data(), expected[c].size() * 4), 0) << "layer " << c;
        }
        // And the comparison can fail: half the leaves give another map.
        const scene::LodLevel half = scene::lodLevel(lod, lod.leafCount / 2);
        const FoliageDraw halfDraw = drawOf(withLod.get(), transforms, &half);
        const auto other = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &halfDraw, 1));
        EXPECT_NE(std::memcmp(expected[0].data(), other[0].data(), expected[0].size() * 4), 0);
    }
}

namespace {

// `side` x `side` stacks of `perStack` horizontal square leaves, each stack along the light ray
// (leaf j of a stack shifted by j * 0.12 along -light), all leaves of one stack of one opacity.
// Leaf ids: the leaves at layer `kept` of every stack come first (ids 1..side^2), so the index prefix
// of side^2 leaves holds one leaf per stack.
scene::CanopyGeometry stacks(uint32_t side, uint32_t perStack, uint32_t kept, glm::dvec3 light) {
    scene::CanopyGeometry g;
    const uint32_t count = side * side;
    g.leafCount = count * perStack;
    g.leafTransparency.resize(g.leafCount);
    light = glm::normalize(light);
    const glm::dvec3 up = -light * (0.12 / std::abs(light.y));
    for (uint32_t j = 0; j < perStack; ++j) {
        const uint32_t layer = (j + perStack - kept) % perStack;  // 0 for the kept layer
        for (uint32_t s = 0; s < count; ++s) {
            const uint32_t id = 1 + layer * count + s;
            g.leafTransparency[id - 1] = 1.f - (0.2f + 0.8f * float(s) / float(count - 1));
            const glm::dvec3 centre = glm::dvec3(0.5 * (s % side), 1.0, 0.5 * (s / side)) + double(j) * up;
            const uint32_t base = uint32_t(g.leafIds.size());
            for (const auto& c : {glm::dvec2(-1, -1), glm::dvec2(1, -1), glm::dvec2(1, 1), glm::dvec2(-1, 1)}) {
                for (int k = 0; k < 3; ++k) g.positions.push_back(float((centre + 0.15 * glm::dvec3(c.x, 0.0, c.y))[k]));
                g.leafIds.push_back(id);
            }
            g.indices.insert(g.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        }
    }
    // Triangles sorted by leaf id: the kept layer's leaves first.
    std::vector<uint32_t> order(g.leafCount);
    for (uint32_t i = 0; i < g.leafCount; ++i) order[i] = i + 1;
    scene::reorderTrianglesByLeafOrder(g.indices, g.leafIds, order);
    return g;
}

}  // namespace

// The count weight conserves the count texel by texel where the dropped leaves lie behind the kept
// ones along the light: one leaf of each 4-leaf stack, weighted 4, reads the whole stack's count.
TEST_F(LodLight, CountWeightConservesTheCountPerTexel) {
    const uint32_t side = 6, perStack = 4, size = 64;
    for (glm::dvec3 light : {glm::dvec3(0.0, -1.0, 0.0), glm::dvec3(0.3, -1.0, 0.2)}) {
        SCOPED_TRACE(testing::Message() << "light " << light.x << "," << light.y << "," << light.z);
        const scene::CanopyGeometry g = stacks(side, perStack, 1, light);
        test::FoliageMeshPtr mesh = makeMesh(context.get(), g, false);
        test::LightPassPtr pass = makeInstancedPass(context.get(), size, 1, 1);
        ASSERT_TRUE(mesh && pass);
        const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};
        const FoliageDraw fullDraw = drawOf(mesh.get(), one);
        FoliageDraw lodDraw = fullDraw;
        lodDraw.indexCount = side * side * 6;
        lodDraw.countWeightScale = float(perStack);  // = sum of all opacities / sum of the kept ones
        const glm::vec3 direction(light);
        const auto full = test::renderFrame(pass.get(), directionalFrame(direction, nullptr, &fullDraw, 1));
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        // The full map is the ray reference's, texel by texel.
        const reference::InstancedScene scene(g.positions, g.indices, g.leafIds, one);
        const test::CompareStats stats =
            test::compareLayer(scene, g.leafTransparency, info.cascades[0].worldToLightPrecise, info.extent, full[0]);
        EXPECT_GT(stats.nonEmpty, 200u);
        const auto lod = test::renderFrame(pass.get(), directionalFrame(direction, nullptr, &lodDraw, 1));
        ASSERT_EQ(std::memcmp(info.cascades[0].worldToLight, lightCascadesInfo(pass.get()).cascades[0].worldToLight, 64), 0)
            << "the same bounds must give the same window";
        // Texel centres within the vertex snap of a leaf edge may go either way in either map.
        const glm::dmat4 m = test::matrixOf(info.cascades[0].worldToLightPrecise);
        uint32_t compared = 0, covered = 0;
        for (uint32_t y = 0; y < size; ++y)
            for (uint32_t x = 0; x < size; ++x) {
                bool nearEdge = false;
                for (size_t t = 0; t < scene.trianglesPerInstance() && !nearEdge; ++t) {
                    const std::array<glm::dvec2, 3> p = test::texelCorners(scene.triangle(0, t), m, size, size);
                    for (int e = 0; e < 3 && !nearEdge; ++e) nearEdge = test::segmentDistance({x + 0.5, y + 0.5}, p[e], p[(e + 1) % 3]) < 1e-3;
                }
                if (nearEdge) continue;
                ++compared;
                const float* a = &full[0][4 * (size_t(y) * size + x)];
                const float* b = &lod[0][4 * (size_t(y) * size + x)];
                ASSERT_EQ(test::isEmptyTexel(a), test::isEmptyTexel(b)) << "texel " << x << "," << y;
                if (test::isEmptyTexel(a)) continue;
                ++covered;
                EXPECT_NEAR(b[3], a[3], 1e-6 * a[3]) << "weighted count at texel " << x << "," << y;
                EXPECT_GE(b[0], a[0] - 1e-6f) << "Zn of the kept leaf in front of the stack's at " << x << "," << y;
                EXPECT_LE(1.f - b[1], 1.f - a[1] + 1e-6f) << "Zf of the kept leaf behind the stack's at " << x << "," << y;
            }
        std::printf("%u texels compared, %u covered\n", compared, covered);
        EXPECT_GT(covered, 200u);
    }
}

// A draw's leafGrowth scales each leaf about its centre: the map is the ray reference of the leaves
// scaled on the CPU, texel by texel, with the count weight applied (CPU instances through cascades;
// the cascades' depth fit makes room for the grown leaves).
TEST_F(LodLight, GrownLeavesAreTheLeavesScaledAboutTheirCentres) {
    const scene::CanopyGeometry g = geometryOf(test::crownLeaves(40, 17, 1.f, 0.06f, 0.16f, true));
    test::FoliageMeshPtr mesh = makeMesh(context.get(), g, true);
    test::LightPassPtr pass = makeInstancedPass(context.get(), 64, 2, 4);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> transforms = {reference::trsTransform(0.4, glm::dvec3(1.0), {0.0, 2.0, 4.0}),
                                                 reference::trsTransform(-0.8, glm::dvec3(1.3, 0.9, 1.1), {1.5, 2.2, 6.5})};
    const CascadeCamera camera = cameraLooking({0.0, 1.7, 0.0}, {0.5, 2.0, 5.0}, 12.f);
    for (float growth : {1.7f, 0.6f}) {
        SCOPED_TRACE(testing::Message() << "growth " << growth);
        FoliageDraw draw = drawOf(mesh.get(), transforms);
        draw.leafGrowth = growth;
        draw.countWeightScale = 0.6f;
        const glm::vec3 light(-0.3f, -1.f, 0.45f);
        const auto layers = test::renderFrame(pass.get(), directionalFrame(light, &camera, &draw, 1));
        const WorldLeaves grown = grownInWorld(g, transforms, growth);
        const reference::InstancedScene scene(grown.positions, grown.indices, grown.leafIds, kIdentity);
        const std::vector<float> transparency = weightedTransparency(g, 0.6f);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        uint32_t nonEmpty = 0;
        for (uint32_t c = 0; c < info.cascadeCount; ++c) {
            SCOPED_TRACE(testing::Message() << "cascade " << c);
            nonEmpty += test::compareLayer(scene, transparency, info.cascades[c].worldToLightPrecise, info.extent, layers[c]).nonEmpty;
        }
        EXPECT_GT(nonEmpty, 40u);
    }
}

// A grown leaf reaches beyond the mesh's box: the fit (window and depth range, with and without a
// camera) makes room for it, so no part of it is clipped away.
TEST_F(LodLight, GrownLeafIsNotClippedByTheFit) {
    const scene::CanopyGeometry g = geometryOf(test::crownLeaves(1, 4, 0.f, 0.2f, 0.2f, false));
    test::FoliageMeshPtr mesh = makeMesh(context.get(), g, true);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> one = {reference::trsTransform(0.3, glm::dvec3(1.0), {0.0, 2.0, 3.0})};
    const CascadeCamera camera = cameraLooking({0.0, 1.7, 0.0}, {0.0, 2.0, 3.0}, 8.f);
    for (const CascadeCamera* cam : {static_cast<const CascadeCamera*>(nullptr), &camera}) {
        test::LightPassPtr pass = makeInstancedPass(context.get(), 64, 1, 1);
        FoliageDraw draw = drawOf(mesh.get(), one);
        draw.leafGrowth = 3.f;
        const glm::vec3 light(0.5f, -1.f, 0.7f);
        const auto layers = test::renderFrame(pass.get(), directionalFrame(light, cam, &draw, 1));
        const WorldLeaves grown = grownInWorld(g, one, 3.0);
        const reference::InstancedScene scene(grown.positions, grown.indices, grown.leafIds, kIdentity);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        SCOPED_TRACE(cam ? "with a camera" : "fitted to the instances");
        const test::CompareStats s = test::compareLayer(scene, {}, info.cascades[0].worldToLightPrecise, info.extent, layers[0]);
        EXPECT_GT(s.nonEmpty, 20u);
        // Every corner of the grown leaf lies inside the layer's window and depth range.
        const double* m = info.cascades[0].worldToLightPrecise;
        for (size_t v = 0; v < grown.positions.size(); v += 3) {
            const glm::dvec3 p(grown.positions[v], grown.positions[v + 1], grown.positions[v + 2]);
            const glm::dvec3 clip(m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
                                  m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]);
            EXPECT_TRUE(std::abs(clip.x) <= 1.0 && std::abs(clip.y) <= 1.0 && clip.z >= 0.0 && clip.z <= 1.0)
                << "grown corner " << v / 3 << " outside the layer: " << clip.x << " " << clip.y << " " << clip.z;
        }
    }
}

// The same through host buffers: positions, the host's leaf-centre stream and its transforms, with
// the barriers canopy.h states (checked by synchronization validation, on in every run of test_lod_light).
TEST_F(LodLight, GrownLeavesFromHostBuffers) {
    host::VulkanHost* h = test::testHost();
    scene::CanopyGeometry g = treeGeometry(120, 0.4f, 8);
    std::vector<float> centres;
    for (const glm::dvec3& c : vertexLeafCentres(g))
        for (int k = 0; k < 3; ++k) centres.push_back(float(c[k]));
    const uint32_t vertexCount = uint32_t(g.leafIds.size());
    const std::vector<Transform34> transforms = {reference::trsTransform(0.7, glm::dvec3(1.0), {0.0, 0.0, 0.0}),
                                                 reference::trsTransform(2.0, glm::dvec3(0.8), {5.0, 0.0, 1.0})};
    const VkBufferUsageFlags dst = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    const VkDeviceSize vertexBytes = VkDeviceSize(vertexCount) * 12, indexBytes = g.indices.size() * 4;
    host::HostBuffer positions = h->createBuffer(vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    host::HostBuffer leafCentres = h->createBuffer(vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    host::HostBuffer indices = h->createBuffer(indexBytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | dst, false);
    host::HostBuffer instances = h->createBuffer(48 * transforms.size(), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    host::HostBuffer staging = h->createBuffer(2 * vertexBytes + indexBytes + 48 * transforms.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    auto* bytes = static_cast<uint8_t*>(staging.mapped);
    std::memcpy(bytes, g.positions.data(), vertexBytes);
    std::memcpy(bytes + vertexBytes, centres.data(), vertexBytes);
    std::memcpy(bytes + 2 * vertexBytes, g.indices.data(), indexBytes);
    for (size_t i = 0; i < transforms.size(); ++i) std::memcpy(bytes + 2 * vertexBytes + indexBytes + 48 * i, transforms[i].data(), 48);

    const scene::FoliageLod lod = scene::orderFoliageForLod(g);  // bounds and leaf radius only (the order is not used)
    (void)lod;
    FoliageMeshDesc desc;
    desc.source = GeometrySource::HostBuffers;
    desc.buffers.position = {positions.buffer, 0, 12, VK_FORMAT_R32G32B32_SFLOAT};
    desc.buffers.leafCentre = {leafCentres.buffer, 0, 12, VK_FORMAT_R32G32B32_SFLOAT};
    desc.buffers.leafRadius = lod.leafRadius;
    desc.buffers.indexBuffer = indices.buffer;
    desc.buffers.indexCount = uint32_t(g.indices.size());
    for (int k = 0; k < 3; ++k) desc.buffers.boundsMin[k] = -4.f, desc.buffers.boundsMax[k] = 8.f;
    test::FoliageMeshPtr mesh = test::makeFoliageMesh(context.get(), desc);
    ASSERT_TRUE(mesh);
    test::LightPassPtr pass = makeInstancedPass(context.get(), 64, 1, 0);
    ASSERT_TRUE(pass);
    FoliageDraw draw = test::bufferDraw(mesh.get(), uint32_t(transforms.size()), instances.buffer);
    draw.leafGrowth = 2.5f;
    // The host's world bounds enclose the grown leaves of both instances (canopy.h).
    const glm::vec3 light(0.35f, -1.f, 0.25f);
    const WorldLeaves grown = grownInWorld(g, transforms, 2.5);
    for (size_t i = 0; i + 2 < grown.positions.size(); i += 3)
        test::includeInWorldBounds(&draw, {grown.positions[i], grown.positions[i + 1], grown.positions[i + 2]}, 1e-3f);
    Result r = Result::VulkanError;
    ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
        test::copyToHostBuffers(cmd, staging.buffer,
                                {{positions.buffer, vertexBytes}, {leafCentres.buffer, vertexBytes}, {indices.buffer, indexBytes},
                                 {instances.buffer, VkDeviceSize(48 * transforms.size())}});
        r = recordLightPassFrame(pass.get(), cmd, directionalFrame(light, nullptr, &draw, 1));
    }), VK_SUCCESS);
    ASSERT_EQ(r, Result::Success) << resultString(r);
    const LightCascadesInfo info = lightCascadesInfo(pass.get());
    const std::vector<float> layer = test::readLayers(pass.get())[0];
    // Host geometry has no opacity stream: every leaf weighs 1.
    const reference::InstancedScene scene(grown.positions, grown.indices, grown.leafIds, kIdentity);
    const test::CompareStats s = test::compareLayer(scene, {}, info.cascades[0].worldToLightPrecise, info.extent, layer);
    EXPECT_GT(s.nonEmpty, 200u);
    for (host::HostBuffer* b : {&positions, &leafCentres, &indices, &instances, &staging}) h->destroy(*b);
}

// The levels of the procedural tree keep the map's integral of the weighted count (what the ground
// under the crown receives in total), its coverage and the crown's depths; stated: integral within
// 4%, covered texels within 10%, mean Zn / Zf drift within 0.15 m (of a 4.4 m deep crown), at
// 1/2 .. 1/16 of the leaves; without growth and weight the integral falls with k / N.
TEST_F(LodLight, LevelsKeepTheIntegralAndCoverageOfTheMap) {
    scene::CanopyGeometry g = treeGeometry(2000, 0.3f);
    const scene::FoliageLod lod = scene::orderFoliageForLod(g);
    test::FoliageMeshPtr mesh = makeMesh(context.get(), g, true);
    const uint32_t size = 256;
    test::LightPassPtr pass = makeInstancedPass(context.get(), size, 1, 1);
    ASSERT_TRUE(mesh && pass);
    // The camera fixes the window: every level is drawn into the same texels.
    const CascadeCamera camera = cameraLooking({0.0, 4.0, -7.0}, {0.0, 4.0, 0.0}, 10.f);
    const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};
    const glm::vec3 light(0.35f, -1.f, 0.25f);
    const FoliageDraw fullDraw = drawOf(mesh.get(), one);
    const auto full = test::renderFrame(pass.get(), directionalFrame(light, &camera, &fullDraw, 1));
    const MapStats f = statsOf(full[0]);
    const LightCascadesInfo fullInfo = lightCascadesInfo(pass.get());
    ASSERT_GT(f.covered, 2000u);
    for (uint32_t divisor : {2u, 4u, 8u, 16u}) {
        const scene::LodLevel level = scene::lodLevel(lod, lod.leafCount / divisor);
        const FoliageDraw draw = drawOf(mesh.get(), one, &level);
        const auto lodMap = test::renderFrame(pass.get(), directionalFrame(light, &camera, &draw, 1));
        const MapStats l = statsOf(lodMap[0]);
        const DepthDrift drift = depthDrift(fullInfo, full[0], lightCascadesInfo(pass.get()), lodMap[0]);
        FoliageDraw bare = draw;
        bare.leafGrowth = 1.f, bare.countWeightScale = 1.f;
        const MapStats b = statsOf(test::renderFrame(pass.get(), directionalFrame(light, &camera, &bare, 1))[0]);
        const double integral = l.integral / f.integral, coverage = double(l.covered) / f.covered;
        std::printf("lod_map leaves=1/%u growth=%.3f weight=%.3f integral=%.4f coverage=%.4f block4=%.3f block16=%.3f "
                    "zn_drift_m=%.3f zf_drift_m=%.3f bare_integral=%.4f bare_coverage=%.4f\n",
                    divisor, double(level.leafGrowth), double(level.countWeightScale), integral, coverage,
                    blockError(full[0], lodMap[0], size, 4), blockError(full[0], lodMap[0], size, 16), drift.nearMetres,
                    drift.farMetres, b.integral / f.integral, double(b.covered) / f.covered);
        EXPECT_NEAR(integral, 1.0, 0.04) << "1/" << divisor;
        EXPECT_NEAR(coverage, 1.0, 0.1) << "1/" << divisor;
        // The crown is 4.4 m deep along this light: Zn and Zf move by at most ~3% of it.
        EXPECT_LT(std::abs(drift.nearMetres), 0.15) << "1/" << divisor;
        EXPECT_LT(std::abs(drift.farMetres), 0.15) << "1/" << divisor;
        EXPECT_NEAR(b.integral / f.integral, 1.0 / divisor, 0.3 / divisor) << "the bare prefix should carry only its own leaves";
    }
}

// A coarser level in the last cascade only (FoliageDraw::cascadeDetail): the other layers are the
// full map's bit for bit, the last keeps its integral.
TEST_F(LodLight, CascadeDetailChangesOnlyItsLayer) {
    scene::CanopyGeometry g = treeGeometry(1000, 0.3f);
    const scene::FoliageLod lod = scene::orderFoliageForLod(g);
    test::FoliageMeshPtr mesh = makeMesh(context.get(), g, true);
    test::LightPassPtr pass = makeInstancedPass(context.get(), 96, 3, 16);
    ASSERT_TRUE(mesh && pass);
    std::vector<Transform34> grove;
    for (int i = 0; i < 9; ++i) grove.push_back(reference::trsTransform(0.7 * i, glm::dvec3(1.0), {5.0 * (i % 3) - 5.0, 0.0, 6.0 + 5.0 * (i / 3)}));
    const CascadeCamera camera = cameraLooking({0.0, 1.7, 0.0}, {0.0, 2.5, 10.0}, 40.f);
    const FoliageDraw fullDraw = drawOf(mesh.get(), grove);
    const auto full = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &fullDraw, 1));
    const scene::LodLevel all = scene::lodLevel(lod, lod.leafCount), coarse = scene::lodLevel(lod, lod.leafCount / 8);
    const FoliageDetail detail[3] = {{all.indexCount, all.countWeightScale, all.leafGrowth},
                                     {all.indexCount, all.countWeightScale, all.leafGrowth},
                                     {coarse.indexCount, coarse.countWeightScale, coarse.leafGrowth}};
    FoliageDraw draw = fullDraw;
    draw.cascadeDetail = detail;
    const auto mixed = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, &camera, &draw, 1));
    for (size_t c = 0; c < 2; ++c)
        EXPECT_EQ(std::memcmp(full[c].data(), mixed[c].data(), full[c].size() * 4), 0) << "layer " << c << " changed";
    EXPECT_NE(std::memcmp(full[2].data(), mixed[2].data(), full[2].size() * 4), 0) << "the last layer kept every leaf";
    const double integral = statsOf(mixed[2]).integral / statsOf(full[2]).integral;
    std::printf("cascade 2 at 1/8 of the leaves: integral %.4f, coverage %.4f\n", integral,
                double(statsOf(mixed[2]).covered) / statsOf(full[2]).covered);
    EXPECT_NEAR(integral, 1.0, 0.04);
}

// The light map may drop leaves that shading draws (a coarser light level). Such a leaf reads the
// map's estimate at its own depth: its transmittance must agree with its neighbours' (the kept leaves
// nearest it) as well as the kept leaves agree among themselves, its error against the exact ray
// cast must be no worse than theirs, it must not fall into a hole of the map (read 1 where the exact
// light is mostly gone), and the leaves nothing shades must stay lit (not read as behind themselves).
TEST_F(LodLight, LeafAbsentFromTheMapReadsItsNeighboursTransmittance) {
    host::VulkanHost* h = test::testHost();
    const float alpha = 0.3f;
    scene::CanopyGeometry g = treeGeometry(2000, alpha);
    const scene::FoliageLod lod = scene::orderFoliageForLod(g);
    test::FoliageMeshPtr mesh = makeMesh(context.get(), g, true);
    test::LightPassPtr pass = makeInstancedPass(context.get(), 256, 1, 1);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};
    const glm::dvec3 light = glm::normalize(glm::dvec3(0.35, -1.0, 0.25));
    // Shading draws every leaf: the sample points are all leaf centres; exact T through the full tree.
    std::vector<glm::vec3> centres(lod.leafCount);
    {
        const std::vector<glm::dvec3> c = vertexLeafCentres(g);
        for (size_t v = 0; v < g.leafIds.size(); ++v) centres[g.leafIds[v] - 1] = glm::vec3(c[v]);
    }
    const reference::InstancedScene scene(g.positions, g.indices, g.leafIds, one);
    std::vector<glm::vec4> points;
    std::vector<double> exact;
    for (const glm::vec3& c : centres) {
        points.push_back(glm::vec4(c, alpha));
        exact.push_back(reference::transmittance(scene, g.leafTransparency, glm::dvec3(c), -light));
    }
    std::vector<uint32_t> rank(lod.leafCount);
    for (uint32_t r = 0; r < lod.leafCount; ++r) rank[lod.order[r] - 1] = r;
    std::vector<glm::vec4> fullT;
    double fullMean = 0;
    for (uint32_t divisor : {1u, 4u, 16u}) {
        SCOPED_TRACE(testing::Message() << "map keeps 1/" << divisor);
        const uint32_t k = lod.leafCount / divisor;
        const scene::LodLevel level = scene::lodLevel(lod, k);
        const FoliageDraw draw = drawOf(mesh.get(), one, &level);
        Result r = Result::VulkanError;
        ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
            r = recordLightPassFrame(pass.get(), cmd, directionalFrame(glm::vec3(light), nullptr, &draw, 1, kComputeSampledConsumer));
        }), VK_SUCCESS);
        ASSERT_EQ(r, Result::Success);
        const std::vector<glm::vec4> out = test::evaluateCascades(*h, lightCascadesInfo(pass.get()), points);
        ASSERT_EQ(out.size(), points.size());
        // Per leaf: |T - exact|, and |T - mean T of its 4 nearest kept leaves|; "lit through a hole":
        // T >= 0.999 where the full-detail map reads below 0.5.
        if (divisor == 1) fullT = out;
        LeafGroup keptGroup, droppedGroup;
        for (uint32_t i = 0; i < lod.leafCount; ++i) {
            std::vector<std::pair<float, uint32_t>> near;
            for (uint32_t j = 0; j < lod.leafCount; ++j)
                if (j != i && rank[j] < k) near.push_back({glm::length(centres[j] - centres[i]), j});
            std::partial_sort(near.begin(), near.begin() + 4, near.end());
            double neighbours = 0;
            for (int n = 0; n < 4; ++n) neighbours += double(out[near[size_t(n)].second].z) / 4.0;
            LeafGroup& group = rank[i] < k ? keptGroup : droppedGroup;
            group.add(out[i].z, exact[i], neighbours, out[i].z >= 0.999f && fullT[i].z < 0.5f);
        }
        std::printf("map 1/%u: present %s; absent %s\n", divisor, keptGroup.text().c_str(), droppedGroup.text().c_str());
        const double meanT = (keptGroup.sumT + droppedGroup.sumT) / lod.leafCount;
        if (divisor == 1) fullMean = meanT;
        EXPECT_NEAR(meanT, fullMean, 0.04) << "the map's light over the crown changed";
        if (droppedGroup.count == 0) continue;
        EXPECT_LE(droppedGroup.spread(), 1.25 * keptGroup.spread() + 0.01) << "absent leaves disagree with their neighbours";
        EXPECT_LE(droppedGroup.error(), 1.25 * keptGroup.error() + 0.01) << "absent leaves are further from the exact light than present ones";
        EXPECT_LE(droppedGroup.holeRate(), 1.5 * keptGroup.holeRate() + 0.01) << "absent leaves fall into holes of the map more often";
    }
}

TEST_F(LodLight, RefusesBadDetailByName) {
    scene::CanopyGeometry g = treeGeometry(50, 0.3f);
    test::FoliageMeshPtr plain = makeMesh(context.get(), g, false), withLod = makeMesh(context.get(), g, true);
    test::LightPassPtr pass = makeInstancedPass(context.get(), 32, 2, 4);
    ASSERT_TRUE(plain && withLod && pass);
    const CascadeCamera camera = cameraLooking({0.0, 1.7, -6.0}, {0.0, 3.0, 0.0}, 20.f);
    const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};
    host::VulkanHost* h = test::testHost();
    auto refused = [&](const FoliageDraw& draw, const char* needle) {
        test::clearCanopyMessages();
        Result r = Result::Success;
        const LightPassFrame frame = directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1);
        EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }), VK_SUCCESS);
        EXPECT_EQ(r, Result::InvalidArgument) << needle;
        for (const auto& m : test::canopyMessages()) EXPECT_EQ(m.find("nan"), std::string::npos) << m;
        EXPECT_TRUE(test::canopyMessageContains(needle)) << "no message names '" << needle << "'";
        EXPECT_EQ(lightCascadesInfo(pass.get()).layout, VK_IMAGE_LAYOUT_UNDEFINED) << "a refused frame recorded something";
    };
    FoliageDraw d = drawOf(plain.get(), one);
    d.leafGrowth = 2.f;
    refused(d, "FoliageMeshDesc::leafGrowth");
    d = drawOf(withLod.get(), one);
    for (float bad : {std::nanf(""), 0.f, -1.f, 2000.f, INFINITY}) {
        d.leafGrowth = bad;
        refused(d, "draws[0].leafGrowth");
    }
    d.leafGrowth = 1.f;
    for (float bad : {std::nanf(""), -0.5f, INFINITY}) {
        d.countWeightScale = bad;
        refused(d, "draws[0].countWeightScale");
    }
    d.countWeightScale = 1.f;
    const FoliageDetail badIndices[2] = {{0, 1.f, 1.f}, {7, 1.f, 1.f}};
    d.cascadeDetail = badIndices;
    refused(d, "draws[0].cascadeDetail[1].indexCount");
    const FoliageDetail badGrowth[2] = {{0, 1.f, std::nanf("")}, {0, 1.f, 1.f}};
    d.cascadeDetail = badGrowth;
    refused(d, "draws[0].cascadeDetail[0].leafGrowth");
    FoliageDraw plainDetail = drawOf(plain.get(), one);
    const FoliageDetail grows[2] = {{0, 1.f, 1.f}, {0, 2.f, 3.f}};
    plainDetail.cascadeDetail = grows;
    refused(plainDetail, "cascadeDetail[1].leafGrowth is not 1");

    // Host-buffer meshes: growth needs the leaf-centre stream and a leaf radius.
    host::HostBuffer buffer = h->createBuffer(4096, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, false);
    const FoliageMeshDesc desc = test::hostBufferMeshDesc(buffer.buffer);
    auto meshRefused = [&](const FoliageMeshDesc& m, const char* needle) { test::expectMeshRefused(context.get(), m, needle); };
    FoliageMeshDesc m = desc;
    m.leafGrowth = true;
    meshRefused(m, "buffers.leafCentre");
    m = desc;
    m.buffers.leafCentre = {buffer.buffer, 0, 12, VK_FORMAT_R32G32B32_SFLOAT};
    meshRefused(m, "buffers.leafRadius");
    m.buffers.leafRadius = std::nanf("");
    meshRefused(m, "buffers.leafRadius");
    m.buffers.leafCentre.format = VK_FORMAT_R8_UNORM;
    m.buffers.leafRadius = 0.1f;
    meshRefused(m, "buffers.leafCentre.format");
    h->destroy(buffer);
    // Memory: the leaf centres are the asset's, 12 bytes per vertex, nothing per instance.
    FoliageMeshDesc cpu;
    cpu.arrays = g.geometry();
    MemoryReport without{}, with{};
    ASSERT_EQ(queryFoliageMeshMemory(context.get(), cpu, &without), Result::Success);
    cpu.leafGrowth = true;
    ASSERT_EQ(queryFoliageMeshMemory(context.get(), cpu, &with), Result::Success);
    VkDeviceSize centresBytes = 0;
    for (uint32_t i = 0; i < with.count; ++i)
        if (std::strcmp(with.entries[i].name, "foliage_mesh.leaf_centres") == 0) centresBytes = with.entries[i].bytes;
    EXPECT_GE(centresBytes, VkDeviceSize(g.leafIds.size()) * 12);
    EXPECT_EQ(with.count, without.count + 2);
}

// Stability: the camera inside the crown (0 m) chooses full detail, bit-identical to no LOD; a tree
// 1e5 m away gets the lowest level, its map finite and its integral the full tree's; a tree of one
// leaf stays one leaf, bit-identical.
TEST_F(LodLight, TreeAtZeroAndFarAndOfOneLeaf) {
    const scene::LodSettings settings;
    for (uint32_t leaves : {1000u, 1u}) {
        SCOPED_TRACE(testing::Message() << leaves << " leaves");
        scene::CanopyGeometry g = treeGeometry(leaves, 0.3f);
        const scene::FoliageLod lod = scene::orderFoliageForLod(g);
        test::FoliageMeshPtr plain = makeMesh(context.get(), g, false), withLod = makeMesh(context.get(), g, true);
        test::LightPassPtr pass = makeInstancedPass(context.get(), 64, 1, 1);
        ASSERT_TRUE(plain && withLod && pass);
        for (double distance : {0.0, 1e5}) {
            SCOPED_TRACE(testing::Message() << "distance " << distance);
            const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), {distance, 0.0, distance})};
            const glm::vec3 eye(lod.crownCentre + glm::vec3(float(distance), 0.f, float(distance)));
            const float d = scene::lodDistance(lod, one[0].data(), distance == 0.0 ? eye : glm::vec3(0.f, 1.7f, 0.f));
            const uint32_t levelIndex = scene::lodLevelIndex(lod, settings, scene::lodLeafPixels(lod, 1.f, d, 0.5f, 720.f));
            const scene::LodLevel level = scene::lodLevel(lod, scene::lodLevelLeaves(lod, settings, levelIndex));
            if (distance == 0.0 || leaves == 1) {
                EXPECT_EQ(level.leaves, lod.leafCount);
            } else {
                EXPECT_EQ(level.leaves, uint32_t(std::ceil(lod.leafCount / 64.0)));
            }
            const FoliageDraw plainDraw = drawOf(plain.get(), one), lodDraw = drawOf(withLod.get(), one, &level);
            const auto expected = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, nullptr, &plainDraw, 1));
            const double expectedArea = texelArea(pass.get(), 64);
            const auto actual = test::renderFrame(pass.get(), directionalFrame({0.35f, -1.f, 0.25f}, nullptr, &lodDraw, 1));
            for (float v : actual[0]) ASSERT_TRUE(std::isfinite(v));
            if (level.leaves == lod.leafCount) {
                EXPECT_EQ(std::memcmp(expected[0].data(), actual[0].data(), expected[0].size() * 4), 0);
            } else {
                // The window grows with the leaves (a larger texel), so compare in world units: count x texel area.
                const double ratio = (statsOf(actual[0]).integral * texelArea(pass.get(), 64)) / (statsOf(expected[0]).integral * expectedArea);
                EXPECT_GT(statsOf(actual[0]).covered, 10u);
                std::printf("1e5 m: %u leaves, growth %.2f, weight %.3f, integral ratio %.3f\n", level.leaves, double(level.leafGrowth),
                            double(level.countWeightScale), ratio);
                EXPECT_NEAR(ratio, 1.0, 0.3) << "16 grown leaves carry the weighted count of 1000";
            }
        }
    }
}
