// Per-asset self-shadow maps (InstancedLightPassDesc::selfShadowBuckets, issue 24 item 3; docs/forest.md
// "Self-shadow maps"), against the independent ray reference:
//   * every layer of a slot is its mesh alone, along its bucket's direction: read back texel by texel
//     against the ray caster of the mesh (ctest/reference/instanced_scene.h) through the matrix the
//     include documents, rebuilt here from its formula (RGBA and stencil encodings); the instances'
//     transforms (rotated, 1e5 m from the origin) do not enter the maps;
//   * the maps are drawn once under a fixed sun and again only when the light's y in the assets'
//     frames changes (a sun turning about the vertical keeps them);
//   * memory by name, refusals by name that record nothing;
//   * through the sample renderer: one tree instance rotated, scaled and moved (near the origin and
//     1e5 m from it), its foliage V against the exact ray cast of the scene, self maps on; and a
//     forest under a sun and a spot light: the spot's V is the same with the maps on and off (the
//     maps are the sun's), the sun's within the bound of the ray cast; one tree under a sun between
//     two buckets, the nearest bucket and the two nearest blended (RenderSettings::selfShadowBlend),
//     against the exact ray cast.
#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "gpu_helpers.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "renderer_figures.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;
using reference::Transform34;

class SelfShadowMaps : public test::ContextTest {};

namespace {

constexpr glm::vec3 kSun{-0.45f, -1.0f, -0.35f};
// The renderer's foliage MAE of V for one instance with self maps (64 buckets of 256^2), measured on
// lavapipe: 0.0824 (cascades of 128^2 without them: 0.1320); the bound leaves room above it.
constexpr double kInstanceMaeBound = 0.095;
// The mean |dV| between the instance at the origin and 1e5 m away (same view relative to it, the
// same surface points within 1 cm), measured on lavapipe: 0.0192 with the maps (its own texels are
// 2.2 cm), 0.1829 with the cascades alone (128^2, read in world-space floats).
constexpr double kFarDifferenceBound = 0.03;
// The sun's foliage MAE over a nine-tree forest with a spot beside it (measured 0.0704).
constexpr double kForestMaeBound = 0.085;
// One tree under a sun 0.45 of a bucket past bucket 11 of 64 (TwoNearestBucketsBlendedAgainstTheRayCast):
// the foliage MAE of V, measured on lavapipe: 0.1407 with the nearest bucket, 0.1358 with the two
// nearest blended; 0.1706 with the second bucket taken on the wrong side (k0 - 1): it fails.
constexpr double kBetweenBucketsMaeBound = 0.155;

// The documented matrix of bucket k (glsl/canopy_self_shadow.glsl, canopySelfShadowMatrix): the
// vertical cylinder (centre c, radius r, half height h) around the mesh's bounds, seen along the
// direction of y `y` and azimuth 2 pi k / K, widened by 2 texels a side; x, y in [-1, 1], z in [0, 1].
glm::dmat4 bucketMatrix(const glm::dvec3& c, double r, double h, double y, uint32_t k, uint32_t buckets, uint32_t size) {
    const double phi = 2.0 * M_PI * k / buckets, s = std::sqrt(1.0 - y * y);
    const glm::dvec3 along(s * std::cos(phi), y, s * std::sin(phi)), across(-std::sin(phi), 0.0, std::cos(phi));
    const glm::dvec3 up = glm::cross(along, across);
    const double pad = 1.0 + 4.0 / size;
    const glm::dvec3 extent(r * pad, (h * s + r * std::abs(y)) * pad, (h * std::abs(y) + r * s) * pad);
    glm::dmat4 m(0.0);
    const glm::dvec3 rows[3] = {across / extent.x, up / extent.y, along / (2.0 * extent.z)};
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) m[col][row] = rows[row][col];
        m[3][row] = -glm::dot(rows[row], c) + (row == 2 ? 0.5 : 0.0);
    }
    m[3][3] = 1.0;
    return m;
}

// The cylinder of a mesh: the centre of its bounds, the xz half diagonal, the half height.
struct Cylinder {
    glm::dvec3 centre;
    double radius, halfHeight;
};
Cylinder cylinderOf(const test::LeafMesh& mesh) {
    glm::dvec3 lo(1e30), hi(-1e30);
    for (size_t i = 0; i + 2 < mesh.positions.size(); i += 3) {
        const glm::dvec3 p(mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]);
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    return {0.5 * (lo + hi), 0.5 * std::hypot(hi.x - lo.x, hi.z - lo.z), 0.5 * (hi.y - lo.y)};
}

struct SelfPass {
    test::FoliageMeshPtr mesh;
    test::LightPassPtr pass;
};

SelfPass makeSelfPass(Context* context, const test::LeafMesh& leaves, uint32_t buckets, uint32_t size,
                      LightMapEncoding encoding = LightMapEncoding::Rgba32f) {
    SelfPass out;
    out.mesh = test::makeFoliageMesh(context, leaves);
    InstancedLightPassDesc desc;
    desc.width = desc.height = 256;
    desc.cascadeCount = 3;
    desc.maxInstances = 16;
    desc.encoding = encoding;
    desc.selfShadowBuckets = buckets;
    desc.selfShadowAssets = 2;
    desc.selfShadowMapSize = size;
    out.pass = test::makeInstancedPass(context, desc);
    return out;
}

CascadeCamera cameraAt(const glm::vec3& position, const glm::vec3& target) {
    CascadeCamera camera;
    const glm::vec3 forward = glm::normalize(target - position);
    for (int k = 0; k < 3; ++k) camera.position[k] = position[k], camera.forward[k] = forward[k];
    camera.shadowDistance = 60.f;
    return camera;
}

// The slot's layers read back, decoded (RGBA floats per texel).
std::vector<float> readSelfLayer(const LightPass* pass, uint32_t layer, uint32_t size, float countScale) {
    const LightCascadesInfo info = lightCascadesInfo(pass);
    const test::EncodedMap map{info.selfShadowImage, info.format, info.encoding, countScale, info.selfShadowCountImage,
                               info.countFormat, {size, size}, info.layout};
    return test::readEncodedLayer(*test::testHost(), map, layer);
}

void expectSlotMatchesTheRayCast(Context* context, LightMapEncoding encoding) {
    // Two instances, turned and one 1e5 m away: the maps are of the mesh alone in object space.
    const test::LeafMesh leaves = test::crownLeaves(200, 7, 1.5f, 0.05f, 0.15f, encoding == LightMapEncoding::Rgba32f);
    constexpr uint32_t kBuckets = 8, kSize = 96;
    SelfPass p = makeSelfPass(context, leaves, kBuckets, kSize, encoding);
    ASSERT_TRUE(p.pass);
    const std::vector<Transform34> placed = {reference::trsTransform(0.7, glm::dvec3(1.2), glm::dvec3(3, 0, -2)),
                                             reference::trsTransform(-2.1, glm::dvec3(0.9), glm::dvec3(1e5, 4, 1e5))};
    std::vector<std::array<float, 12>> rows(placed.begin(), placed.end());
    FoliageDraw draw = test::cpuDraw(p.mesh.get(), rows);
    draw.selfShadowSlot = 1;
    const CascadeCamera camera = cameraAt({8.f, 5.f, 8.f}, {3.f, 1.f, -2.f});
    const LightPassFrame frame = test::directionalFrame(kSun, &camera, &draw, 1);
    test::renderFrame(p.pass.get(), frame);
    const LightCascadesInfo info = lightCascadesInfo(p.pass.get());
    ASSERT_EQ(info.selfShadowLayersDrawn, kBuckets);
    const double y = double(glm::normalize(kSun).y);
    EXPECT_NEAR(info.selfShadow.params[1], y, 1e-6);
    const reference::InstancedScene alone(leaves.positions, leaves.indices, leaves.leafIds, {reference::kIdentityTransform});
    const Cylinder cyl = cylinderOf(leaves);
    for (uint32_t k = 0; k < kBuckets; ++k) {
        SCOPED_TRACE(testing::Message() << "bucket " << k);
        const glm::dmat4 m = bucketMatrix(cyl.centre, cyl.radius, cyl.halfHeight, y, k, kBuckets, kSize);
        double matrix[16];
        for (int i = 0; i < 16; ++i) matrix[i] = m[i / 4][i % 4];
        const std::vector<float> texels = readSelfLayer(p.pass.get(), kBuckets + k, kSize, info.selfShadow.asset[3][1]);
        const test::CompareStats s = test::compareLayer(alone, leaves.transparency, matrix, {kSize, kSize}, texels, test::slackOf(encoding));
        EXPECT_GT(s.nonEmpty, 500u);
    }
}

}  // namespace

TEST_F(SelfShadowMaps, EveryLayerIsTheAssetAloneAlongItsBucket) { expectSlotMatchesTheRayCast(context.get(), LightMapEncoding::Rgba32f); }

TEST_F(SelfShadowMaps, EveryLayerIsTheAssetAloneAlongItsBucketStencil) {
    expectSlotMatchesTheRayCast(context.get(), LightMapEncoding::Rg16UnormStencil);
}

TEST_F(SelfShadowMaps, DrawnOnceForAFixedSunAndAgainWhenItsElevationChanges) {
    const test::LeafMesh leaves = test::crownLeaves(50, 3, 1.f, 0.05f, 0.1f, false);
    SelfPass p = makeSelfPass(context.get(), leaves, 4, 32);
    ASSERT_TRUE(p.pass);
    const std::vector<std::array<float, 12>> rows = {reference::trsTransform(0.3, glm::dvec3(1), glm::dvec3(0))};
    FoliageDraw draw = test::cpuDraw(p.mesh.get(), rows);
    draw.selfShadowSlot = 0;
    const CascadeCamera camera = cameraAt({5.f, 3.f, 5.f}, {0.f, 0.f, 0.f});
    const auto drawn = [&](glm::vec3 sun, float lightY = kSelfShadowFromLight, bool keep = false) {
        LightPassFrame frame = test::directionalFrame(sun, &camera, &draw, 1);
        frame.selfShadowLightY = lightY;
        frame.keepMap = keep;
        test::renderFrame(p.pass.get(), frame);
        return lightCascadesInfo(p.pass.get()).selfShadowLayersDrawn;
    };
    EXPECT_EQ(drawn(kSun), 4u);
    EXPECT_EQ(drawn(kSun), 4u);                                    // the same sun: kept
    EXPECT_EQ(drawn(glm::vec3(0.35f, -1.f, -0.45f)), 4u);          // turned about the vertical: the same y
    EXPECT_EQ(drawn(kSun, float(glm::normalize(kSun).y)), 4u);     // the same y given
    EXPECT_EQ(drawn(kSun, 0.f, true), 4u);                         // keepMap: nothing drawn
    EXPECT_EQ(drawn(glm::vec3(-0.45f, -0.5f, -0.35f)), 8u);        // a lower sun: drawn again
    EXPECT_EQ(lightCascadesInfo(p.pass.get()).selfShadow.asset[1][3], 1.f);
    EXPECT_EQ(lightCascadesInfo(p.pass.get()).selfShadow.asset[3][3], 0.f);  // slot 1: never drawn
}

TEST_F(SelfShadowMaps, MemoryByName) {
    InstancedLightPassDesc desc;
    desc.width = desc.height = 64;
    desc.selfShadowBuckets = 16;
    desc.selfShadowAssets = 3;
    desc.selfShadowMapSize = 128;
    for (LightMapEncoding encoding : {LightMapEncoding::Rgba32f, LightMapEncoding::Rg16UnormStencil}) {
        desc.encoding = encoding;
        MemoryReport report;
        ASSERT_EQ(queryInstancedLightPassMemory(context.get(), desc, &report), Result::Success);
        VkDeviceSize maps = 0, counts = 0;
        for (uint32_t i = 0; i < report.count; ++i) {
            if (std::string(report.entries[i].name) == "light_pass.self_shadow_maps") maps = report.entries[i].bytes;
            if (std::string(report.entries[i].name) == "light_pass.self_shadow_counts") counts = report.entries[i].bytes;
        }
        const VkDeviceSize texels = VkDeviceSize(16) * 3 * 128 * 128;
        EXPECT_GE(maps, texels * (encoding == LightMapEncoding::Rgba32f ? 16 : 4));
        EXPECT_EQ(counts > 0, encoding == LightMapEncoding::Rg16UnormStencil);
        if (counts) {
            EXPECT_GE(counts, texels);
        }
    }
}

TEST_F(SelfShadowMaps, RefusedByNameRecordingNothing) {
    const auto refusedDesc = [&](InstancedLightPassDesc desc, const char* needle) {
        test::clearCanopyMessages();
        LightPass* pass = nullptr;
        EXPECT_EQ(createInstancedLightPass(context.get(), desc, &pass), Result::InvalidArgument) << needle;
        EXPECT_EQ(pass, nullptr);
        EXPECT_TRUE(test::canopyMessageContains(needle)) << needle;
    };
    InstancedLightPassDesc desc;
    desc.width = desc.height = 64;
    desc.selfShadowBuckets = 4;
    desc.selfShadowAssets = 1;
    desc.selfShadowMapSize = 32;
    InstancedLightPassDesc spot = desc;
    spot.lightType = LightType::Spot;
    refusedDesc(spot, "directional lights only");
    InstancedLightPassDesc many = desc;
    many.selfShadowBuckets = kMaxSelfShadowBuckets + 1;
    refusedDesc(many, "selfShadowBuckets");
    InstancedLightPassDesc none = desc;
    none.selfShadowAssets = 0;
    refusedDesc(none, "selfShadowAssets");
    InstancedLightPassDesc tiny = desc;
    tiny.selfShadowMapSize = 4;
    refusedDesc(tiny, "selfShadowMapSize");

    const test::LeafMesh leaves = test::crownLeaves(20, 5, 1.f, 0.05f, 0.1f, false);
    SelfPass p = makeSelfPass(context.get(), leaves, 4, 32);
    test::FoliageMeshPtr other = test::makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(p.pass && other);
    const std::vector<std::array<float, 12>> rows = {reference::trsTransform(0.0, glm::dvec3(1), glm::dvec3(0))};
    const CascadeCamera camera = cameraAt({5.f, 3.f, 5.f}, {0.f, 0.f, 0.f});
    const auto refusedFrame = [&](std::vector<FoliageDraw> draws, float lightY, const char* needle) {
        test::clearCanopyMessages();
        LightPassFrame frame = test::directionalFrame(kSun, &camera, draws.data(), uint32_t(draws.size()));
        frame.selfShadowLightY = lightY;
        EXPECT_EQ(fitLightPassFrame(p.pass.get(), frame), Result::InvalidArgument) << needle;
        EXPECT_TRUE(test::canopyMessageContains(needle)) << needle;
    };
    FoliageDraw draw = test::cpuDraw(p.mesh.get(), rows), second = test::cpuDraw(other.get(), rows);
    draw.selfShadowSlot = 2;  // the pass has 2 slots
    refusedFrame({draw}, kSelfShadowFromLight, "draws[0].selfShadowSlot 2");
    draw.selfShadowSlot = second.selfShadowSlot = 0;
    refusedFrame({draw, second}, kSelfShadowFromLight, "two different meshes");
    refusedFrame({draw}, 1.5f, "selfShadowLightY");
    refusedFrame({draw}, NAN, "selfShadowLightY");
    EXPECT_EQ(lightCascadesInfo(p.pass.get()).selfShadowLayersDrawn, 0u);
}

// ---- through the sample renderer ----

namespace {

// One tree of the embedded forest's first asset, drawn once as an instance set placed by `placement`.
scene::Scene oneInstance(const glm::mat4& placement) {
    scene::ProceduralForestParams params;
    params.treeCount = 1;
    params.assets = 1;
    params.tree.leafCount = 800;
    params.ground = false;
    scene::Scene forest = scene::makeProceduralForest(params);
    forest.instanceSets.at(0).transforms = {placement};
    return forest;
}

render::RenderSettings vSettings(bool selfMaps) {
    // V against the ray cast of the leaf transparency: the paper's leaf, direct only (docs/lighting.md).
    render::RenderSettings s = bench::vAgainstRayCastSettings(160, 120, 512);
    s.aovs = true;
    s.selfShadowMaps = selfMaps;
    s.selfShadowBuckets = 64;
    s.selfShadowMapSize = 256;
    return s;
}

struct VError {
    double mae = 0.0, meanV = 0.0, meanExact = 0.0;
    size_t pixels = 0;
};

// Foliage V of light 0 (the sun, travelling along `lightDirection`) against the exact ray cast of `scene` (the pixels'
// positions minus `origin`, cast in a copy of the scene moved by -origin: the AOV's float positions
// far from the origin hold only their rounding, the same for every method).
VError foliageError(const render::RenderedImage& img, const reference::LightCasters& casters, const glm::dvec3& lightDirection,
                    const glm::dvec3& origin, double skip = 1e-3) {
    VError e;
    const render::AovImages& aov = img.aov;
    for (uint32_t y = 0; y < aov.height; ++y)
        for (uint32_t x = 0; x < aov.width; ++x) {
            if (std::lround(aov.surfaceClass(x, y)) != 1) continue;
            const size_t i = size_t(y) * aov.width + x;
            const glm::dvec3 p = glm::dvec3(aov.position[4 * i], aov.position[4 * i + 1], aov.position[4 * i + 2]) - origin;
            const double exact = casters.transmittance(p, lightDirection, skip), v = aov.v(x, y, 0);
            e.mae += std::abs(v - exact), e.meanV += v, e.meanExact += exact, ++e.pixels;
        }
    if (e.pixels) e.mae /= double(e.pixels), e.meanV /= double(e.pixels), e.meanExact /= double(e.pixels);
    return e;
}

// One tree instance turned 37 degrees and scaled 1.1, moved to `origin`, seen from 7, 6, 9 m off it:
// the image and, near the origin, the foliage V against the exact ray cast.
struct InstanceRender {
    render::RenderedImage image;
    VError error;
};
InstanceRender renderInstance(const glm::dvec3& origin, bool selfMaps) {
    const glm::mat4 turn = glm::rotate(glm::mat4(1.f), glm::radians(37.f), glm::vec3(0, 1, 0)) * glm::scale(glm::mat4(1.f), glm::vec3(1.1f));
    const scene::Scene placed = oneInstance(glm::translate(glm::mat4(1.f), glm::vec3(origin)) * turn);
    render::RenderSettings s = vSettings(selfMaps);
    // Coarse cascades (a tree far from the camera, as the forest's far rings see it): the maps' texel
    // is the finer one, so they shade every leaf (near the camera the renderer keeps the cascades).
    s.lightMapSize = 128;
    s.cameraPosition = glm::vec3(origin + glm::dvec3(7.0, 6.0, 9.0));
    s.cameraTarget = glm::vec3(origin + glm::dvec3(0.0, 3.0, 0.0));
    InstanceRender out;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), placed, s, &out.image, nullptr, &error)) << error;
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(oneInstance(turn));
    out.error = foliageError(out.image, *casters, glm::normalize(glm::dvec3(s.lightDirection)), origin);
    std::printf("self_shadow_instance origin=%g self_maps=%d pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", origin.x,
                selfMaps ? 1 : 0, out.error.pixels, out.error.mae, out.error.meanV, out.error.meanExact);
    return out;
}

// Mean |V a - V b| over the pixels foliage in both that show the same surface point (positions,
// less each image's origin, within 1 cm: 1e5 m out the rasteriser's float vertices move some edges by
// a pixel), and how many.
double meanVDifference(const render::AovImages& a, const glm::dvec3& originA, const render::AovImages& b, const glm::dvec3& originB,
                       size_t* pixels) {
    double sum = 0.0;
    *pixels = 0;
    for (uint32_t y = 0; y < a.height; ++y)
        for (uint32_t x = 0; x < a.width; ++x) {
            if (std::lround(a.surfaceClass(x, y)) != 1 || std::lround(b.surfaceClass(x, y)) != 1) continue;
            const size_t i = 4 * (size_t(y) * a.width + x);
            const glm::dvec3 pa = glm::dvec3(a.position[i], a.position[i + 1], a.position[i + 2]) - originA;
            const glm::dvec3 pb = glm::dvec3(b.position[i], b.position[i + 1], b.position[i + 2]) - originB;
            if (glm::distance(pa, pb) > 0.01) continue;
            sum += std::abs(a.v(x, y, 0) - b.v(x, y, 0));
            ++*pixels;
        }
    return *pixels ? sum / double(*pixels) : 1.0;
}

}  // namespace

TEST(SelfShadowRender, RotatedInstanceMatchesTheRayCast) {
    CANOPY_REQUIRE_DEVICE();
    const VError off = renderInstance(glm::dvec3(0.0), false).error, on = renderInstance(glm::dvec3(0.0), true).error;
    EXPECT_GT(on.pixels, 1500u);
    EXPECT_LT(on.mae, kInstanceMaeBound);
    EXPECT_LT(on.mae, 0.75 * off.mae) << "the maps should beat cascades whose texel is coarser than theirs";
    EXPECT_LT(std::abs(on.meanV - on.meanExact), 0.03);
}

TEST(SelfShadowRender, FarFromTheOriginReadsTheMapsAsAtTheOrigin) {
    CANOPY_REQUIRE_DEVICE();
    // 1e5 m out a float world position holds 8 mm steps, too coarse for a ray cast from it; the
    // object-space lookup does not see them: V there is V at the origin, pixel for pixel.
    const glm::dvec3 far(1e5, 0.0, -1e5);
    double difference[2] = {};  // with the maps, with the cascades alone
    for (const bool selfMaps : {true, false}) {
        const InstanceRender near = renderInstance(glm::dvec3(0.0), selfMaps), out = renderInstance(far, selfMaps);
        size_t pixels = 0;
        difference[selfMaps ? 0 : 1] = meanVDifference(near.image.aov, glm::dvec3(0.0), out.image.aov, far, &pixels);
        std::printf("self_shadow_far self_maps=%d pixels=%zu mean_v_difference=%.4f mean_v=%.4f/%.4f\n", selfMaps ? 1 : 0, pixels,
                    difference[selfMaps ? 0 : 1], near.error.meanV, out.error.meanV);
        EXPECT_GT(pixels, 500u);
        if (selfMaps) {
            EXPECT_NEAR(near.error.meanV, out.error.meanV, 0.005);
        }
    }
    EXPECT_LT(difference[0], kFarDifferenceBound);
    EXPECT_LT(difference[0], 0.25 * difference[1]) << "the cascades read in world space lose more 1e5 m out than the maps";
}

TEST(SelfShadowRender, ForestUnderASunAndASpot) {
    CANOPY_REQUIRE_DEVICE();
    // Nine trees of three assets; the sun (light 0) has self maps, the spot (light 1) its own map.
    scene::ProceduralForestParams params;
    params.treeCount = 9;
    params.tree.leafCount = 400;
    params.ground = false;
    const scene::Scene forest = scene::makeProceduralForest(params);
    const auto lit = [&](bool selfMaps) {
        render::RenderSettings s = vSettings(selfMaps);
        s.cameraPosition = glm::vec3(14.f, 8.f, 16.f);
        s.cameraTarget = glm::vec3(0.f, 2.5f, 0.f);
        render::SceneLight sun, spot;
        spot.kind = LightType::Spot;
        spot.position = glm::vec3(6.f, 12.f, 6.f);
        spot.direction = glm::vec3(-0.5f, -1.f, -0.5f);
        spot.halfAngleDegrees = 40.f;
        s.lights = {sun, spot};
        render::RenderedImage img;
        std::string error;
        EXPECT_TRUE(render::renderScene(*test::testHost(), forest, s, &img, nullptr, &error)) << error;
        return img;
    };
    const render::RenderedImage on = lit(true), off = lit(false);
    ASSERT_EQ(on.aov.lightCount, 2u);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(forest);
    const glm::dvec3 sunDirection = glm::normalize(glm::dvec3(render::SceneLight{}.direction));
    const VError sunOn = foliageError(on, *casters, sunDirection, glm::dvec3(0.0));
    const VError sunOff = foliageError(off, *casters, sunDirection, glm::dvec3(0.0));
    std::printf("self_shadow_forest pixels=%zu sun_mae_on=%.4f sun_mae_off=%.4f mean_v_on=%.4f mean_exact=%.4f\n", sunOn.pixels, sunOn.mae,
                sunOff.mae, sunOn.meanV, sunOn.meanExact);
    // Measured (lavapipe): the sun's MAE 0.0704 with the maps, 0.0606 without (nine trees close to the
    // camera, 512^2 cascades: the maps' bucket and the other crowns read at the sphere's front cost
    // more than their finer texel gains here; docs/forest.md), mean V 0.862 against 0.826.
    EXPECT_GT(sunOn.pixels, 2000u);
    EXPECT_LT(sunOn.mae, kForestMaeBound);
    EXPECT_LT(std::abs(sunOn.meanV - sunOn.meanExact), 0.05);
    // The spot's V does not see the sun's maps: the same pixels, the same V.
    double worst = 0.0;
    size_t compared = 0;
    for (uint32_t y = 0; y < on.aov.height; ++y)
        for (uint32_t x = 0; x < on.aov.width; ++x) {
            if (std::lround(on.aov.surfaceClass(x, y)) != 1 || std::lround(off.aov.surfaceClass(x, y)) != 1) continue;
            worst = std::max(worst, double(std::abs(on.aov.v(x, y, 1) - off.aov.v(x, y, 1))));
            ++compared;
        }
    EXPECT_GT(compared, 2000u);
    EXPECT_EQ(worst, 0.0);
}

namespace {

// One tree at the origin, 64 buckets of 256^2, under a sun whose azimuth lies 0.45 of a bucket's step
// past bucket 11, its foliage V against the exact ray cast: the nearest bucket (the default), or
// buckets 11 and 12 blended by the angle (RenderSettings::selfShadowBlend).
VError betweenBucketsError(bool blend) {
    const scene::Scene placed = oneInstance(glm::mat4(1.f));
    render::RenderSettings s = vSettings(true);
    s.selfShadowBlend = blend;
    s.lightMapSize = 128;  // coarse cascades: the maps' texel is the finer one, they shade every leaf
    const double azimuth = 11.45 * 2.0 * M_PI / double(s.selfShadowBuckets);
    s.lightDirection = glm::vec3(float(0.6 * std::cos(azimuth)), -0.8f, float(0.6 * std::sin(azimuth)));
    s.cameraPosition = glm::vec3(7.f, 6.f, 9.f);
    s.cameraTarget = glm::vec3(0.f, 3.f, 0.f);
    render::RenderedImage img;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), placed, s, &img, nullptr, &error)) << error;
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(placed);
    const VError e = foliageError(img, *casters, glm::normalize(glm::dvec3(s.lightDirection)), glm::dvec3(0.0));
    std::printf("self_shadow_between_buckets blend=%d pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", blend ? 1 : 0, e.pixels, e.mae,
                e.meanV, e.meanExact);
    return e;
}

}  // namespace

TEST(SelfShadowRender, TwoNearestBucketsBlendedAgainstTheRayCast) {
    CANOPY_REQUIRE_DEVICE();
    // The blend is an option, not the default: on canopy_forest_rings it reads 0.003-0.005 more MAE than
    // the nearest bucket (docs/lod.md "V by distance with LOD"), as the study's exact own-tree V does.
    const VError nearest = betweenBucketsError(false), blended = betweenBucketsError(true);
    EXPECT_GT(blended.pixels, 1500u);
    EXPECT_EQ(blended.pixels, nearest.pixels);
    EXPECT_LT(nearest.mae, kBetweenBucketsMaeBound);
    EXPECT_LT(blended.mae, kBetweenBucketsMaeBound);
    EXPECT_LT(blended.mae, nearest.mae + 0.01) << "the second bucket should be the one on the light's other side";
}

namespace {

// A 3 x 3 grove of the embedded forest's first asset seen from above its edge, LOD off or on with
// fullDetailPixels 8 (the renderer's 4: at 160 x 120 the trees then keep 293 of their 7,200 leaves,
// grown ~5x); self maps 64 x 256^2 and coarse cascades (as the forest's far rings have them).
VError lodGroveError(bool lod) {
    scene::ProceduralForestParams params;
    params.treeCount = 9;
    params.assets = 1;
    params.tree.leafCount = 800;
    params.ground = false;
    const scene::Scene grove = scene::makeProceduralForest(params);
    render::RenderSettings s = vSettings(true);
    s.lightMapSize = 128;
    s.lod = lod;
    s.lodSettings.fullDetailPixels = 8.f;
    s.cameraPosition = glm::vec3(0.f, 12.f, 22.f);
    s.cameraTarget = glm::vec3(0.f, 3.f, 0.f);
    render::RenderedImage img;
    render::RenderStats stats;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), grove, s, &img, &stats, &error)) << error;
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(grove);  // every leaf: the full trees
    const VError e = foliageError(img, *casters, glm::normalize(glm::dvec3(s.lightDirection)), glm::dvec3(0.0));
    std::string shadingLeaves = "all";
    for (const auto& [key, value] : stats.features.lod)
        if (key == "shading_leaves") shadingLeaves = value;
    std::printf("self_shadow_lod lod=%d shading_leaves=%s of %zu pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", lod ? 1 : 0,
                shadingLeaves.c_str(), grove.leaves.size() * 9, e.pixels, e.mae, e.meanV, e.meanExact);
    return e;
}

}  // namespace

TEST(SelfShadowRender, GrownLodLeavesReadTheFullTreesMapUnbiased) {
    CANOPY_REQUIRE_DEVICE();
    // A grown leaf's point mostly lies where the whole tree has no leaf (only 1/g^2 of its area is the
    // kept leaf itself), so the whole tree's maps must not take a whole leaf off their count there.
    // Measured (lavapipe): LOD off MAE 0.0804, mean V 0.7426 against 0.7134 (the coarse cascades'
    // part); LOD on 0.0679, 0.7264 against 0.7167. With a whole leaf taken off (the defect) LOD on
    // read 0.1404, 0.8342 against 0.7167: it fails both bounds.
    const VError full = lodGroveError(false), lod = lodGroveError(true);
    EXPECT_GT(lod.pixels, 1500u);
    EXPECT_LT(std::abs(lod.meanV - lod.meanExact), 0.02) << "LOD's grown leaves read the whole trees' self maps too light";
    EXPECT_LT(lod.mae, full.mae + 0.01) << "LOD's leaves should cost at most 0.01 of V's MAE (issue 24)";
}
