// Wind (issue 14): glsl/canopy_wind.glsl on the GPU against its CPU twin (canopy/wind.h), the light
// map of a posed tree against the independent ray caster on the CPU-posed geometry (texel-exact, as
// test_forest_light defines it), the wind weights of the procedural and a glTF tree, and the
// stability cases: strength 0 is the rest pose bit for bit, a huge strength stays finite and bounded,
// a time of 1e7 s poses as precisely as a time of 0.
#include <canopy/canopy.h>
#include <canopy/gltf.h>
#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "gpu_helpers.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "test_host.h"
#include "wind_eval_comp.h"

using namespace canopy;
using reference::kIdentityTransform;
using reference::Transform34;
using test::kTransferConsumer;

// The tests that need a context on the test host (skipped without a device).
class WindLight : public test::ContextTest {};

namespace {

const glm::vec3 kLight(0.3f, -1.f, 0.2f);

// A small procedural tree's foliage (object space = the scene's world space) with its wind weights.
struct WindTree {
    scene::Scene scene;
    test::LeafMesh mesh;
    std::vector<layout::WindVertex> wind;  // per mesh vertex
    std::vector<float> windFloats;         // the same, as GeometryDesc::wind
};

WindTree makeTree(uint32_t leaves, uint32_t seed) {
    WindTree t;
    scene::ProceduralTreeParams params;
    params.leafCount = leaves;
    params.seed = seed;
    params.ground = false;
    t.scene = scene::makeProceduralTree(params);
    scene::CanopyGeometry g = scene::buildCanopyGeometry(t.scene, /*includeOccluders*/ false);
    scene::attachWind(g, t.scene, scene::computeWindWeights(t.scene));
    t.mesh.positions = g.positions;
    t.mesh.texcoords = g.texcoords;
    t.mesh.leafIds = g.leafIds;
    t.mesh.indices = g.indices;
    t.mesh.leafCount = g.leafCount;
    t.mesh.transparency = g.leafTransparency;
    t.windFloats = g.wind;
    t.wind.resize(g.wind.size() / 8);
    std::memcpy(t.wind.data(), g.wind.data(), g.wind.size() * sizeof(float));
    return t;
}

test::FoliageMeshPtr makeMesh(Context* context, const WindTree& tree, bool withWind = true) {
    FoliageMeshDesc desc;
    desc.arrays = tree.mesh.desc();
    if (withWind) desc.arrays.wind = tree.windFloats.data();
    return test::makeFoliageMesh(context, desc);
}

// One cascade of square layers.
test::LightPassPtr makePass(Context* context, uint32_t size, uint32_t maxInstances) {
    return test::makeInstancedPass(context, size, 1, maxInstances);
}

LightPassFrame frameOf(const FoliageDraw* draw, const WindDesc* wind) {
    LightPassFrame frame;
    for (int k = 0; k < 3; ++k) frame.light.direction[k] = kLight[k];
    frame.draws = draw;
    frame.drawCount = 1;
    frame.wind = wind;
    frame.consumer = kTransferConsumer;
    return frame;
}

// What the stability tests draw: the tree (`leaves` leaves, `seed`) as a mesh with its wind, one
// instance of it where it stands, and a one-cascade pass of `size`^2 texels.
struct WindSetUp {
    WindTree tree;
    test::FoliageMeshPtr mesh;
    test::LightPassPtr pass;
    FoliageDraw draw;
};
WindSetUp windSetUp(Context* context, uint32_t leaves, uint32_t seed, uint32_t size) {
    WindSetUp s{makeTree(leaves, seed), nullptr, nullptr, {}};
    s.mesh = makeMesh(context, s.tree);
    s.pass = makePass(context, size, 1);
    s.draw.mesh = s.mesh.get();
    s.draw.instanceCount = 1;
    s.draw.transforms = kIdentityTransform.data();
    return s;
}

WindDesc windAt(double time, float strength, float gust = 0.3f, glm::vec3 direction = {1.f, 0.f, 0.4f}) {
    WindDesc w;
    w.time = time;
    w.strength = strength;
    w.gust = gust;
    for (int k = 0; k < 3; ++k) w.direction[k] = direction[k];
    return w;
}

// The mesh posed by the CPU twin in each instance's object space (the direction from the instance's
// own rows and the world wind), then placed in world space in double: one world-space mesh of all
// instances, compared through the identity transform.
test::LeafMesh posedWorld(const WindTree& tree, const std::vector<Transform34>& transforms, const WindDesc& desc) {
    const layout::WindFrame frame = wind::frameBlock(desc);
    test::LeafMesh out = tree.mesh;
    out.positions.clear();
    out.indices.clear();
    out.leafIds.clear();
    const uint32_t n = uint32_t(tree.wind.size());
    for (size_t i = 0; i < transforms.size(); ++i) {
        const Transform34& t = transforms[i];
        const glm::vec3 dir = wind::objectDirection(glm::vec4(t[0], t[1], t[2], t[3]), glm::vec4(t[4], t[5], t[6], t[7]),
                                                    glm::vec4(t[8], t[9], t[10], t[11]), glm::vec3(frame.direction));
        for (uint32_t v = 0; v < n; ++v) {
            const glm::vec3 p(tree.mesh.positions[3 * v], tree.mesh.positions[3 * v + 1], tree.mesh.positions[3 * v + 2]);
            const glm::vec3 posed = wind::pose(p, tree.wind[v].pivot, tree.wind[v].weights, dir, frame.direction.w, frame.phases);
            const glm::dvec3 w = reference::transformPoint(t, glm::dvec3(posed));
            out.positions.insert(out.positions.end(), {float(w.x), float(w.y), float(w.z)});
            out.leafIds.push_back(tree.mesh.leafIds[v]);
        }
        for (uint32_t index : tree.mesh.indices) out.indices.push_back(index + uint32_t(i) * n);
    }
    return out;
}


// The posed light map of `transforms` against the reference on the CPU-posed geometry.
void checkPosedAgainstReference(Context* context, const WindTree& tree, const std::vector<Transform34>& transforms,
                                const WindDesc& wind) {
    test::FoliageMeshPtr mesh = makeMesh(context, tree);
    test::LightPassPtr pass = makePass(context, 96, uint32_t(transforms.size()));
    ASSERT_TRUE(mesh && pass);
    FoliageDraw draw;
    draw.mesh = mesh.get();
    draw.instanceCount = uint32_t(transforms.size());
    draw.transforms = transforms.front().data();
    const auto layers = test::renderFrame(pass.get(), frameOf(&draw, &wind));
    EXPECT_TRUE(lightPassFeatures(pass.get()).wind);
    test::compareAllLayers(posedWorld(tree, transforms, wind), {kIdentityTransform}, pass.get(), layers, 200);
}

}  // namespace

// ---- the GLSL include against its CPU twin, on the device ----

// Random and edge cases through ctest/glsl/wind_eval.comp. Bound: the two evaluate the same IEEE
// float operations in the same order (no contraction on either side); they can differ only where the
// device's 1/x or sqrt is not correctly rounded, by a few units in the last place of the
// displacement (|d| <= 4 ulp(|posed|) + 4 ulp(|displacement bound|) here). On lavapipe the
// difference measured is printed (bits differing, largest error).
TEST(WindTwin, GlslMatchesCpuOnTheDevice) {
    CANOPY_REQUIRE_DEVICE();
    host::VulkanHost* h = test::testHost();
    struct Case {
        glm::vec4 position, pivot, weights, row0, row1, row2, wind, phases;
    };
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f), unit(0.f, 1.f);
    std::vector<Case> cases;
    for (int i = 0; i < 4096; ++i) {
        Case c{};
        const float scale = i % 7 == 0 ? 1e4f : 3.f;
        c.position = glm::vec4(scale * u(rng), scale * unit(rng), scale * u(rng), 1.f);
        c.pivot = glm::vec4(glm::vec3(c.position) + 0.1f * glm::vec3(u(rng), u(rng), u(rng)), i % 3 == 0 ? 0.f : 1.f);
        c.weights = glm::vec4(scale * unit(rng), scale * unit(rng), unit(rng), unit(rng));
        const Transform34 t = reference::trsTransform(6.3 * unit(rng), glm::dvec3(0.5 + unit(rng), 0.5 + unit(rng), 0.5 + unit(rng)),
                                                      glm::dvec3(100.0 * u(rng)));
        c.row0 = glm::vec4(t[0], t[1], t[2], t[3]);
        c.row1 = glm::vec4(t[4], t[5], t[6], t[7]);
        c.row2 = glm::vec4(t[8], t[9], t[10], t[11]);
        const float strengths[] = {0.f, 0.5f, 1.f, 3.9f, 1e30f, -1.f, 2.f};
        c.wind = glm::vec4(u(rng), i % 11 == 0 ? 1.f : u(rng), u(rng), strengths[i % 7]);
        if (i % 13 == 0) c.wind = glm::vec4(0.f, 1.f, 0.f, 1.f);  // vertical: no horizontal direction
        c.phases = glm::vec4(unit(rng), unit(rng), unit(rng), unit(rng));
        if (i % 17 == 0) c.phases = glm::vec4(0.f, 0.99999994f, 0.5f, 0.25f);
        cases.push_back(c);
    }
    test::ComputeKernel kernel(*h, wind_eval_comp, sizeof wind_eval_comp, 2, false, 16);
    host::HostBuffer in = h->createBuffer(cases.size() * sizeof(Case), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    host::HostBuffer out = h->createBuffer(cases.size() * 32, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memcpy(in.mapped, cases.data(), cases.size() * sizeof(Case));
    kernel.bind({in.buffer, out.buffer});
    const glm::uvec4 push(uint32_t(cases.size()), 0, 0, 0);
    ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { kernel.record(cmd, &push, sizeof push, uint32_t(cases.size())); }),
              VK_SUCCESS);
    const auto* gpu = static_cast<const glm::vec4*>(out.mapped);
    uint32_t differing = 0;
    double largest = 0.0;
    for (size_t i = 0; i < cases.size(); ++i) {
        const Case& c = cases[i];
        const glm::vec3 dir = wind::objectDirection(c.row0, c.row1, c.row2, glm::vec3(c.wind));
        const glm::vec3 posed = wind::pose(glm::vec3(c.position), c.pivot, c.weights, dir, c.wind.w, c.phases);
        const float bound = wind::displacementBound(glm::vec3(c.position), c.pivot, c.weights, c.wind.w);
        EXPECT_EQ(gpu[2 * i].w, wind::wave(c.phases.x)) << "wave of case " << i;
        for (int k = 0; k < 3; ++k) {
            const float tolerance = 4.f * (std::nextafter(std::fabs(posed[k]), INFINITY) - std::fabs(posed[k])) +
                                    4.f * (std::nextafter(bound, INFINITY) - bound);
            EXPECT_NEAR(gpu[2 * i][k], posed[k], tolerance) << "posed component " << k << " of case " << i;
            EXPECT_NEAR(gpu[2 * i + 1][k], dir[k], 4e-7f) << "direction component " << k << " of case " << i;
            const bool same = std::bit_cast<uint32_t>(gpu[2 * i][k]) == std::bit_cast<uint32_t>(posed[k]);
            differing += !same;
            largest = std::max(largest, double(std::fabs(gpu[2 * i][k] - posed[k])));
        }
    }
    std::printf("wind twin: %zu cases on %s: %u of %zu posed components differ in any bit, largest difference %.3g\n", cases.size(),
                h->deviceDescription().c_str(), differing, 3 * cases.size(), largest);
    h->destroy(in);
    h->destroy(out);
}

// ---- the light map of a posed tree against the ray caster on the CPU-posed geometry ----

TEST_F(WindLight, PosedTreeMatchesRayReference) {
    const WindTree tree = makeTree(300, 2);
    {
        SCOPED_TRACE("one tree at the origin, strength 1.5, t = 2.3 s");
        checkPosedAgainstReference(context.get(), tree, {kIdentityTransform}, windAt(2.3, 1.5));
    }
    {
        // Rotated and scaled instances: the vertex stage derives each instance's object-space wind
        // from the folded rows (L^-T w); the reference from the instance's own transform.
        SCOPED_TRACE("two instances turned and scaled, strength 2, t = 7.9 s");
        checkPosedAgainstReference(context.get(), tree,
                                   {reference::trsTransform(0.9, glm::dvec3(1.2, 0.8, 1.0), {0.0, 0.0, 0.0}),
                                    reference::trsTransform(-2.1, glm::dvec3(0.9), {9.0, 0.5, -3.0})},
                                   windAt(7.9, 2.f, 0.f, {-0.3f, 0.f, 1.f}));
    }
}

// The single-tree layer (createLightPass + setWind) poses the same way.
TEST_F(WindLight, SingleTreeLayerPoses) {
    const WindTree tree = makeTree(200, 5);
    LightPassDesc desc;
    desc.geometry = tree.mesh.desc();
    desc.geometry.wind = tree.windFloats.data();
    desc.width = desc.height = 96;
    SingleTreeLightPass* raw = nullptr;
    ASSERT_EQ(createLightPass(context.get(), desc, &raw), Result::Success);
    test::SingleTreePassPtr pass(raw);
    DirectionalLight light;
    for (int k = 0; k < 3; ++k) light.direction[k] = kLight[k];
    ASSERT_EQ(setLight(pass.get(), light), Result::Success);
    const WindDesc wind = windAt(1.1, 1.f, 0.5f);
    ASSERT_EQ(setWind(pass.get(), &wind), Result::Success);
    Result r = Result::VulkanError;
    ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass.get(), cmd, kTransferConsumer); }),
              VK_SUCCESS);
    ASSERT_EQ(r, Result::Success);
    EXPECT_TRUE(lightPassFeatures(pass.get()).wind);
    test::compareSingleTreeMap(posedWorld(tree, {kIdentityTransform}, wind), {kIdentityTransform}, pass.get(), 200);
    // LightPassDesc::fit (Foliage by default) fits the rest pose's outline grown by the wind's reach:
    // every posed vertex lies inside the window, with its texel of margin, and inside the depth range.
    ASSERT_EQ(desc.fit, LightMapFit::Foliage);
    const LightMapInfo info = lightMapInfo(pass.get());
    const test::LeafMesh posedLeaves = posedWorld(tree, {kIdentityTransform}, wind);
    for (size_t v = 0; 3 * v < posedLeaves.positions.size(); ++v) {
        const glm::dvec4 clip = test::matrixOf(info) *
                                glm::dvec4(posedLeaves.positions[3 * v], posedLeaves.positions[3 * v + 1], posedLeaves.positions[3 * v + 2], 1.0);
        EXPECT_LE(std::max(std::abs(clip.x), std::abs(clip.y)), 1.0 - 2.0 / 96 + 1e-6) << "posed vertex " << v << " outside the window";
        EXPECT_TRUE(clip.z >= 0.0 && clip.z <= 1.0) << "posed vertex " << v << " depth " << clip.z;
    }
    // The CPU scene posed by the twin is the same geometry.
    const scene::Scene posed = scene::poseScene(tree.scene, scene::computeWindWeights(tree.scene), wind);
    const test::LeafMesh reference = posedWorld(tree, {kIdentityTransform}, wind);
    scene::CanopyGeometry g = scene::buildCanopyGeometry(posed, false);
    ASSERT_EQ(g.positions.size(), reference.positions.size());
    EXPECT_EQ(std::memcmp(g.positions.data(), reference.positions.data(), g.positions.size() * sizeof(float)), 0);
}

// ---- stability ----

// Strength 0: the light map and its matrix are those of no wind at all, bit for bit; on the CPU the
// positions are the input's own bits.
TEST(WindStability, StrengthZeroIsTheRestPoseBitForBit) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    const WindSetUp set = windSetUp(context.get(), 300, 3, 96);
    ASSERT_TRUE(set.mesh && set.pass);
    const auto rest = test::renderFrame(set.pass.get(), frameOf(&set.draw, nullptr));
    EXPECT_FALSE(lightPassFeatures(set.pass.get()).wind);
    const LightCascadesInfo restInfo = lightCascadesInfo(set.pass.get());
    const WindDesc calm = windAt(123.4, 0.f, 1.f);
    const auto still = test::renderFrame(set.pass.get(), frameOf(&set.draw, &calm));
    EXPECT_TRUE(lightPassFeatures(set.pass.get()).wind) << "the wind pipeline ran, at strength 0";
    const LightCascadesInfo stillInfo = lightCascadesInfo(set.pass.get());
    ASSERT_EQ(rest[0].size(), still[0].size());
    EXPECT_EQ(std::memcmp(rest[0].data(), still[0].data(), rest[0].size() * sizeof(float)), 0) << "the light maps differ";
    EXPECT_EQ(std::memcmp(restInfo.cascades[0].worldToLight, stillInfo.cascades[0].worldToLight, 64), 0);
    const scene::Scene posed = scene::poseScene(set.tree.scene, scene::computeWindWeights(set.tree.scene), calm);
    for (size_t p = 0; p < posed.primitives.size(); ++p)
        EXPECT_EQ(std::memcmp(posed.primitives[p].positions.data(), set.tree.scene.primitives[p].positions.data(),
                              posed.primitives[p].positions.size() * sizeof(glm::vec3)),
                  0);
}

// A huge strength (1e30, FLT_MAX) poses like kWindMaxStrength: every position finite, every
// displacement within the bound, and the light map still matches the reference (the fit's bounds
// grew by the displacement at the peak strength).
TEST(WindStability, HugeStrengthIsFiniteAndBounded) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    const WindTree tree = makeTree(300, 4);
    for (float strength : {1e30f, FLT_MAX}) {
        SCOPED_TRACE(testing::Message() << "strength " << strength);
        const WindDesc storm = windAt(5.0, strength, 1.f);
        EXPECT_EQ(wind::frameBlock(storm).direction.w, layout::kWindMaxStrength);
        const test::LeafMesh posed = posedWorld(tree, {kIdentityTransform}, storm);
        float largest = 0.f;
        for (size_t v = 0; v < tree.wind.size(); ++v) {
            const glm::vec3 rest(tree.mesh.positions[3 * v], tree.mesh.positions[3 * v + 1], tree.mesh.positions[3 * v + 2]);
            const glm::vec3 moved(posed.positions[3 * v], posed.positions[3 * v + 1], posed.positions[3 * v + 2]);
            ASSERT_TRUE(std::isfinite(moved.x) && std::isfinite(moved.y) && std::isfinite(moved.z)) << "vertex " << v;
            const float d = glm::length(moved - rest);
            EXPECT_LE(d, wind::displacementBound(rest, tree.wind[v].pivot, tree.wind[v].weights, strength)) << "vertex " << v;
            largest = std::max(largest, d);
        }
        std::printf("strength %g: largest displacement %.3f m (tree height %.2f m)\n", double(strength), double(largest), 6.0);
        EXPECT_GT(largest, 0.1f);
        EXPECT_LT(largest, 3.f);
        checkPosedAgainstReference(context.get(), tree, {kIdentityTransform}, storm);
    }
}

// Phases are reduced in double on the CPU: at t = 1e7 s the frame-to-frame motion is as smooth as at
// t = 0 (a float time would advance in steps of 1 s there: 2^-23 * 1e7), and the light map of that
// instant matches the reference on the CPU-posed geometry.
TEST(WindStability, TenMillionSecondsKeepsItsPrecision) {
    const double dt = 1.0 / 60.0;
    for (double start : {0.0, 1e7}) {
        const layout::WindFrame a = wind::frameBlock(windAt(start, 1.f)), b = wind::frameBlock(windAt(start + dt, 1.f));
        const double step[3] = {wind::kTrunkHz * dt, wind::kBranchHz * dt, wind::kLeafHz * dt};
        for (int k = 0; k < 3; ++k) {
            double advance = double(b.phases[k]) - double(a.phases[k]);
            advance -= std::floor(advance);
            EXPECT_NEAR(advance, step[k], 2e-7) << "phase " << k << " at t = " << start;
        }
    }
    // The largest vertex motion over one frame, over a second of frames, at 0 and at 1e7 s: alike.
    const WindTree tree = makeTree(200, 6);
    const scene::SceneWind weights = scene::computeWindWeights(tree.scene);
    double fastest[2] = {0.0, 0.0};
    for (int s = 0; s < 2; ++s) {
        const double start = s == 0 ? 0.0 : 1e7;
        std::vector<glm::vec3> previous = tree.scene.primitives[1].positions;
        scene::posePositions(previous, weights.primitives[1], windAt(start, 1.f));
        for (int f = 1; f <= 60; ++f) {
            std::vector<glm::vec3> now = tree.scene.primitives[1].positions;
            scene::posePositions(now, weights.primitives[1], windAt(start + f * dt, 1.f));
            for (size_t v = 0; v < now.size(); ++v) fastest[s] = std::max(fastest[s], double(glm::length(now[v] - previous[v])));
            previous = now;
        }
    }
    std::printf("largest motion over one 1/60 s frame: %.5f m at t = 0, %.5f m at t = 1e7 s\n", fastest[0], fastest[1]);
    EXPECT_GT(fastest[1], 0.2 * fastest[0]);
    EXPECT_LT(fastest[1], 5.0 * fastest[0]);
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    checkPosedAgainstReference(context.get(), tree, {kIdentityTransform}, windAt(1e7 + 0.37, 1.2f));
}

// A bad wind is refused naming the field, and nothing is recorded.
TEST(WindStability, RefusesBadWind) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    const WindSetUp set = windSetUp(context.get(), 50, 1, 32);
    const std::pair<WindDesc, const char*> bad[] = {{windAt(NAN, 1.f), "time"},
                                                    {windAt(1.0, -1.f), "strength"},
                                                    {windAt(1.0, INFINITY), "strength"},
                                                    {windAt(1.0, 1.f, 1.5f), "gust"},
                                                    {windAt(1.0, 1.f, 0.f, {NAN, 0.f, 0.f}), "direction"}};
    for (const auto& [wind, field] : bad) {
        test::clearCanopyMessages();
        Result r = Result::Success;
        const LightPassFrame frame = frameOf(&set.draw, &wind);
        ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(set.pass.get(), cmd, frame); }),
                  VK_SUCCESS);
        EXPECT_EQ(r, Result::InvalidArgument);
        ASSERT_FALSE(test::canopyMessages().empty());
        EXPECT_NE(test::canopyMessages().back().find(std::string("WindDesc.") + field), std::string::npos) << test::canopyMessages().back();
    }
    EXPECT_EQ(lightPassRasterCount(set.pass.get()), 0u);
}

// ---- the weights ----

TEST(WindWeights, ProceduralTree) {
    const WindTree tree = makeTree(500, 9);
    const scene::SceneWind w = scene::computeWindWeights(tree.scene);
    EXPECT_NEAR(w.root.x, 0.f, 1e-4f);
    EXPECT_NEAR(w.root.y, 0.f, 1e-4f);
    EXPECT_NEAR(w.root.z, 0.f, 1e-4f);
    glm::vec3 lo, hi;
    tree.scene.boundsAll(&lo, &hi);
    EXPECT_NEAR(w.height, hi.y, 1e-4f);
    ASSERT_EQ(w.primitives.size(), tree.scene.primitives.size());
    for (size_t p = 0; p < tree.scene.primitives.size(); ++p) {
        const scene::Primitive& prim = tree.scene.primitives[p];
        for (size_t v = 0; v < prim.positions.size(); ++v) {
            const layout::WindVertex& x = w.primitives[p][v];
            const bool leaf = prim.surface == scene::SurfaceClass::Foliage;
            // Trunk reach h^2 / H of the vertex itself (wood) or of its leaf's pivot (leaves).
            const glm::vec3 anchor = leaf ? glm::vec3(x.pivot) : prim.positions[v];
            EXPECT_NEAR(x.weights.x, anchor.y * anchor.y / w.height, 1e-4f);
            EXPECT_NEAR(x.weights.y, std::hypot(anchor.x, anchor.z), 1e-4f);
            EXPECT_EQ(x.pivot.w, leaf ? 1.f : 0.f);
            EXPECT_TRUE(x.weights.z >= 0.f && x.weights.z < 1.f && x.weights.w >= 0.f && x.weights.w < 1.f);
        }
    }
    // Every vertex of a leaf hangs on one pivot, one of the leaf's own vertices.
    const scene::Primitive& leaves = tree.scene.primitives[1];
    for (size_t v = 0; v + 3 < leaves.positions.size(); v += 4) {
        const glm::vec4 pivot = w.primitives[1][v].pivot;
        bool ownVertex = false;
        for (size_t k = 0; k < 4; ++k) {
            EXPECT_EQ(w.primitives[1][v + k].pivot, pivot);
            EXPECT_EQ(w.primitives[1][v + k].weights.w, w.primitives[1][v].weights.w);
            ownVertex |= glm::vec3(pivot) == leaves.positions[v + k];
        }
        EXPECT_TRUE(ownVertex);
    }
}

// A glTF tree (Quaternius CommonTree_1 in ctest/data): finite weights, the root at the bottom of the
// trunk, the ground-less scene's leaves all weighted.
TEST(WindWeights, GltfTree) {
    const std::string path = test::env("CANOPY_ASSETS_DIR") + "/quaternius-commontree1/CommonTree_1.gltf";
    scene::Scene s;
    std::string error;
    ASSERT_EQ(gltf::loadScene(path, {}, &s, &error), Result::Success) << error;
    ASSERT_TRUE(s.hasFoliage());
    const scene::SceneWind w = scene::computeWindWeights(s);
    glm::vec3 lo, hi;
    s.bounds(scene::SurfaceClass::Occluder, &lo, &hi);
    EXPECT_NEAR(w.root.y, lo.y, 1e-5f);
    EXPECT_GT(w.height, 0.f);
    size_t leafVertices = 0;
    for (size_t p = 0; p < s.primitives.size(); ++p)
        for (const layout::WindVertex& x : w.primitives[p]) {
            for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(x.pivot[k]) && std::isfinite(x.weights[k]));
            leafVertices += x.pivot.w == 1.f;
        }
    size_t foliageVertices = 0;
    for (const scene::Primitive& p : s.primitives)
        if (p.surface == scene::SurfaceClass::Foliage) foliageVertices += p.positions.size();
    EXPECT_EQ(leafVertices, foliageVertices);
    const scene::Scene posed = scene::poseScene(s, w, windAt(3.0, 1.f));
    double moved = 0.0;
    for (size_t p = 0; p < s.primitives.size(); ++p)
        for (size_t v = 0; v < s.primitives[p].positions.size(); ++v)
            moved = std::max(moved, double(glm::length(posed.primitives[p].positions[v] - s.primitives[p].positions[v])));
    EXPECT_GT(moved, 0.0);
    EXPECT_LT(moved, 0.2 * w.height);
}
