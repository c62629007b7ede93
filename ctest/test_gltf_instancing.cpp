// glTF instancing end to end (issue 24 item 1): node instancing and EXT_mesh_gpu_instancing load
// into one object-space asset and a list of transforms, never a flattened copy per instance.
//  * memory: `canopy render` of a 100,000-instance .glb against the same tree 2,500 times, peak
//    resident set of the child process (canopy_forest_gltf_memory): at most 150 B per extra instance;
//  * the scene's transforms released at creation: every tree still lit and shadowed from the records;
//  * 1 instance (a world-space primitive, the same picture as the plain node) and 10^6 instances
//    (loaded only: one asset, the tree's vertices once, every transform the file's);
//  * 1e5 m from the origin: the parent's translation composed in double, rounded once to float;
//  * every tree behind the camera: a frame with no foliage pixel, nothing non-finite;
//  * bad transforms refused by their JSON path (NaN, zero scale, zero quaternion, a singular
//    matrix, a cycle, an accessor past its buffer); a negative scale is kept, mirrored.
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <cmath>
#include <limits>

#include "aov_reference.h"
#include "gltf_test_assets.h"
#include "render_frame.h"
#include "renderer_figures.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;
using test::json;

namespace {

// loadScene with instances kept; *error the message of a failure.
Result loadKept(const std::filesystem::path& path, scene::Scene* s, std::string* error) {
    gltf::LoadOptions options;
    options.keepInstances = true;
    return gltf::loadScene(path.string(), options, s, error);
}

scene::Scene loadInstanced(const std::filesystem::path& path) {
    scene::Scene s;
    std::string error;
    EXPECT_EQ(loadKept(path, &s, &error), Result::Success) << error;
    return s;
}

std::string loadError(const std::filesystem::path& path) {
    scene::Scene s;
    std::string error;
    EXPECT_NE(loadKept(path, &s, &error), Result::Success) << path;
    return error;
}

size_t vertexCount(const scene::Scene& s) {
    size_t n = 0;
    for (const scene::Primitive& p : s.primitives) n += p.positions.size();
    return n;
}

// The transform the file describes for placement p under a parent translated by `offset`, in double.
glm::dmat4 expectedTransform(const test::Placement& p, const glm::dvec3& offset) {
    // The writer stores float TRS; the loader composes them in double.
    const glm::dvec3 at = glm::dvec3(glm::vec3(p.at)) + offset;
    const double c = double(std::cos(0.5f * p.yaw)), s = double(std::sin(0.5f * p.yaw));
    const double cosYaw = c * c - s * s, sinYaw = 2.0 * s * c;  // the unit quaternion (0, s, 0, c) as a yaw
    const double k = double(p.scale);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(cosYaw * k, 0.0, -sinYaw * k, 0.0);
    m[1] = glm::dvec4(0.0, k, 0.0, 0.0);
    m[2] = glm::dvec4(sinYaw * k, 0.0, cosYaw * k, 0.0);
    m[3] = glm::dvec4(at, 1.0);
    return m;
}

// Largest |loaded - expected| over the transforms' elements, rotation/scale and translation apart.
void transformErrors(const std::vector<glm::mat4>& loaded, const std::vector<test::Placement>& trees, const glm::dvec3& offset,
                     double* linear, double* translation) {
    *linear = *translation = 0.0;
    for (size_t i = 0; i < loaded.size() && i < trees.size(); ++i) {
        const glm::dmat4 e = expectedTransform(trees[i], offset);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) {
                const double d = std::abs(double(loaded[i][c][r]) - e[c][r]);
                (c == 3 ? *translation : *linear) = std::max(c == 3 ? *translation : *linear, d);
            }
    }
}

size_t classPixels(const render::AovImages& a, float surfaceClass) {
    size_t n = 0;
    for (size_t i = 0; i + 3 < a.position.size(); i += 4) n += a.position[i + 3] == surfaceClass;
    return n;
}

}  // namespace

// ---- memory: the 100,000-instance file against the 2,500-instance one ----
// canopy_forest_gltf_memory writes both files and measures `canopy render` on each (child processes,
// wait4's peak resident set, the runner under validation, its cascades reaching 40 m so that both
// light maps draw the same trees). What this test guards is what an instance costs once loaded: the
// renderer's instance record (48 B, three rows, read in place by Canopy's light pass) and Canopy's
// culling box (28 B); the renderer releases the scene's own transforms as soon as its records hold
// them (SceneRenderer::createReleasingTransforms). Measured under validation 81.3 B (lavapipe,
// docs/forest.md) and 120.1 B in a fresh clone's CI run, when the renderer's creation (the scene's
// transforms still held then: ~134 B) was the peak; so the bound is 150 B. Under validation the peak is set before the frame: with the scene's transforms
// kept and a second copy of them held through the frame (128 B an instance more) it measured 116.7 B,
// so this test guards the load never flattening (~54,000 B an instance, 5.47 GB at 100,000: fails)
// and growth of that order, not tens of bytes; the report's headline (no validation) is the figure. The goal (100 B per extra instance, +20 % of the whole) is the report's
// headline forest_gltf_bytes_per_instance with its verdict.
#ifdef CANOPY_GLTF_MEMORY_TOOL
TEST(GltfInstancingMemory, HundredThousandInstancesAreNeverFlattened) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path out = test::processTempDir() / "memory.txt";
    std::string err;
    ASSERT_EQ(test::runCommand(std::string(CANOPY_GLTF_MEMORY_TOOL) + " --validation --reps 3 > '" + out.string() + "'", &err), 0) << err;
    const std::string text = test::readText(out);
    std::printf("%s", text.c_str());
    long peakKb[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        const std::string key = std::string("instances=") + (k ? "100000" : "2500");
        const size_t at = text.find(key);
        ASSERT_NE(at, std::string::npos) << text;
        const size_t rss = text.find("peak_rss_kb=", at);
        ASSERT_NE(rss, std::string::npos) << text;
        peakKb[k] = std::stol(text.substr(rss + 12));
    }
    EXPECT_GT(peakKb[0], 0);
    const double bytesPerExtraInstance = double(peakKb[1] - peakKb[0]) * 1024.0 / 97500.0;
    EXPECT_LE(bytesPerExtraInstance, 150.0) << text;  // 81.3-120.1 measured; flattened: ~54,000
    EXPECT_NE(text.find("forest_gltf_memory_bound bound_kb="), std::string::npos) << text;
}
#endif

// ---- 1 and 10^6 instances ----
TEST(GltfInstancingLoad, OneInstanceIsAWorldSpacePrimitiveWhereTheFilePlacesIt) {
    const std::filesystem::path dir = test::processTempDir();
    const std::vector<test::Placement> one = {{glm::vec3(3.f, 1.f, -2.f), 0.9f, 1.3f}};
    test::InstancedForestLayout layout;
    layout.leaves = 30;
    layout.ground = false;
    for (const bool gpu : {true, false}) {
        SCOPED_TRACE(gpu ? "EXT_mesh_gpu_instancing" : "node instancing");
        layout.gpuInstancing = gpu;
        const scene::Scene s = loadInstanced(test::writeInstancedForest(dir, gpu ? "one-gpu.glb" : "one-node.glb", one, layout));
        EXPECT_TRUE(s.instanceSets.empty());
        scene::ProceduralTreeParams params;
        params.leafCount = 30;
        params.ground = false;
        const scene::Scene tree = scene::makeProceduralTree(params);
        ASSERT_EQ(s.primitives.size(), tree.primitives.size());
        const glm::dmat4 m = expectedTransform(one[0], glm::dvec3(0.0));
        double worst = 0.0;
        for (size_t p = 0; p < tree.primitives.size(); ++p) {
            ASSERT_EQ(s.primitives[p].positions.size(), tree.primitives[p].positions.size());
            for (size_t v = 0; v < tree.primitives[p].positions.size(); ++v) {
                const glm::dvec3 expected = glm::dvec3(m * glm::dvec4(glm::dvec3(tree.primitives[p].positions[v]), 1.0));
                worst = std::max(worst, glm::length(glm::dvec3(s.primitives[p].positions[v]) - expected));
            }
        }
        EXPECT_LT(worst, 2e-6) << "metres";
        EXPECT_EQ(s.primitives[1].surface, scene::SurfaceClass::Foliage);
    }
}

TEST(GltfInstancingLoad, AMillionGpuInstancesAreOneAssetAndAMillionTransforms) {
    const std::filesystem::path dir = test::processTempDir();
    const std::vector<test::Placement> trees = test::squarePlacements(1000000, 3.f);
    test::InstancedForestLayout layout;
    layout.leaves = 10;
    layout.branches = 1;
    layout.ground = false;
    const scene::Scene s = loadInstanced(test::writeInstancedForest(dir, "million.glb", trees, layout));
    ASSERT_EQ(s.instanceSets.size(), 1u);
    ASSERT_EQ(s.instanceSets[0].transforms.size(), trees.size());
    scene::ProceduralTreeParams params;
    params.leafCount = 10;
    params.branchCount = 1;
    params.ground = false;
    EXPECT_EQ(vertexCount(s), vertexCount(scene::makeProceduralTree(params))) << "the tree's vertices once, not per instance";
    EXPECT_EQ(s.leaves.size(), 10u);
    for (const scene::Primitive& p : s.primitives) EXPECT_EQ(p.instanceSet, 0);
    double linear = 0.0, translation = 0.0;
    transformErrors(s.instanceSets[0].transforms, trees, glm::dvec3(0.0), &linear, &translation);
    EXPECT_LT(linear, 1e-6);
    EXPECT_LT(translation, 1e-3) << "metres: the grid reaches 3 km, whose float spacing is 0.24 mm";
    const std::vector<scene::ClassificationRow> rows = scene::classificationTable(s);
    size_t foliage = 0;
    for (const scene::ClassificationRow& r : rows)
        if (r.surface == scene::SurfaceClass::Foliage) foliage += r.instances;
    EXPECT_EQ(foliage, trees.size());
}

// ---- far from the origin ----
// The parent node's 1e5 m translation is composed with every instance in double and rounded once to
// float: each translation within half a float step at 1e5 (3.9 mm) of the exact value, rotation and
// scale within 1e-6; drawn from a camera beside them, the trees fill the view where they stand.
TEST(GltfInstancingFar, TreesAHundredKilometresOutLoadToTheFloatStepAndRender) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const glm::dvec3 offset(1e5, 0.0, -1e5);
    const std::vector<test::Placement> trees = test::squarePlacements(400, 5.f);
    test::InstancedForestLayout layout;
    layout.leaves = 60;
    layout.parentOffset = offset;
    const scene::Scene s = loadInstanced(test::writeInstancedForest(dir, "far.glb", trees, layout));
    ASSERT_EQ(s.instanceSets.size(), 1u);
    double linear = 0.0, translation = 0.0;
    transformErrors(s.instanceSets[0].transforms, trees, offset, &linear, &translation);
    const double halfStep = 0.5 * double(std::nextafter(1e5f, 2e5f) - 1e5f);
    EXPECT_LE(translation, halfStep + 1e-9);
    EXPECT_LT(linear, 1e-6);
    // The same forest at the origin, seen from the same place relative to it: as many leaf pixels
    // within 10 % (float positions step by 7.8 mm out there), each inside the forest's square.
    layout.parentOffset = glm::dvec3(0.0);
    const scene::Scene home = loadInstanced(test::writeInstancedForest(dir, "home.glb", trees, layout));
    size_t leafPixels[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        const glm::vec3 at = k ? glm::vec3(offset) : glm::vec3(0.f);
        render::RenderSettings settings = test::directForestView(96, 72, at + glm::vec3(-6.f, 6.f, -6.f), at + glm::vec3(20.f, 2.f, 20.f), 256);
        settings.aovs = true;
        settings.shadowDistance = 80.f;
        const test::RenderedFrame f = test::renderFrameOrFail(k ? s : home, settings);
        leafPixels[k] = classPixels(f.image.aov, 1.f);
        size_t outside = 0;
        const render::AovImages& a = f.image.aov;
        for (size_t i = 0; i + 3 < a.position.size(); i += 4) {
            if (a.position[i + 3] == 0.f || a.position[i + 3] == 3.f) continue;  // sky, ground
            const double x = double(a.position[i]) - double(at.x), z = double(a.position[i + 2]) - double(at.z);
            outside += !(x > -5.0 && x < 105.0 && z > -5.0 && z < 105.0);
        }
        EXPECT_EQ(outside, 0u) << (k ? "far" : "home");
    }
    EXPECT_GT(leafPixels[0], size_t(96 * 72 / 20));
    EXPECT_NEAR(double(leafPixels[1]), double(leafPixels[0]), 0.1 * double(leafPixels[0]));
    std::printf("  leaf pixels: %zu at the origin, %zu at 1e5 m\n", leafPixels[0], leafPixels[1]);
}

// ---- every tree behind the camera ----
TEST(GltfInstancingRender, EveryTreeBehindTheCameraDrawsNoLeaf) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    test::InstancedForestLayout layout;
    layout.leaves = 60;
    const scene::Scene s = loadInstanced(test::writeInstancedForest(dir, "behind.glb", test::squarePlacements(100, 4.f), layout));
    ASSERT_EQ(s.instanceSets.size(), 1u);
    // The forest covers x, z in [0, 36]; the camera stands at z = -2 looking away towards -z.
    render::RenderSettings settings = test::directForestView(64, 48, glm::vec3(18.f, 3.f, -2.f), glm::vec3(18.f, 2.f, -40.f), 256);
    settings.aovs = true;
    const test::RenderedFrame f = test::renderFrameOrFail(s, settings);
    EXPECT_EQ(classPixels(f.image.aov, 1.f), 0u);
    EXPECT_EQ(classPixels(f.image.aov, 2.f), 0u);
    // The same forest turned round is in view: the view test is not blind.
    settings.cameraTarget = glm::vec3(18.f, 2.f, 30.f);
    EXPECT_GT(classPixels(test::renderFrameOrFail(s, settings).image.aov, 1.f), size_t(64 * 48 / 10));
}

// ---- the scene's transforms released at creation ----
// SceneRenderer::createReleasingTransforms (what `canopy render` makes) empties the scene's instance
// transforms as soon as the renderer's records hold them, before the light stage, the pipelines and
// the far tier are made: each of those must place every tree from the records. A 100-tree forest on its
// ground, LOD and the far tier off and then on (the near trees leaves, the far ones impostors): against
// the exact ray cast of the scene as loaded (ctest/aov_reference.h), the foliage's V within 0.1 per
// pixel on average and its mean within 0.05, the shadowed ground's mean V within 0.05 (its per-pixel
// error is the cascades' edges: 0.17 and 0.40 measured), impostors drawn with the far tier, and the
// transforms gone, the set's name kept. Measured (lavapipe): foliage MAE 0.022 / 0.069, mean V off by
// 0.003 / 0.019; shadowed ground's mean off by 0.007 / 0.028; 52 impostors. Seen failing with the
// light stage counting the released transforms (no tree in the light pass: the shadowed ground's mean
// V 0.55 against the exact 0.28) and with the far tier reading them (no per-instance fades: the frame
// crashed).
TEST(GltfInstancingRender, ReleasedTransformsStillPlaceAndShadowEveryTree) {
    CANOPY_REQUIRE_DEVICE();
    test::InstancedForestLayout layout;
    layout.leaves = 60;
    const scene::Scene loaded =
        loadInstanced(test::writeInstancedForest(test::processTempDir(), "released.glb", test::squarePlacements(100, 4.f), layout));
    ASSERT_EQ(loaded.instanceSets.size(), 1u);
    ASSERT_EQ(loaded.instanceSets[0].transforms.size(), 100u);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(loaded);
    for (const bool farTier : {false, true}) {
        scene::Scene s = loaded;
        render::RenderSettings settings = bench::vAgainstRayCastSettings(96, 72, 512);
        settings.cascades = 3;
        settings.cameraPosition = glm::vec3(-4.f, 7.f, -4.f);
        settings.cameraTarget = glm::vec3(18.f, 0.f, 18.f);
        settings.lightDirection = glm::normalize(glm::vec3(0.4f, -1.f, 0.3f));
        settings.aovs = true;
        settings.lod = settings.impostors = farTier;
        settings.impostorPixels = 12.f;
        settings.occluderShadows = true;  // the trunks' shadows on the ground: the ray cast has them
        std::string error;
        const std::unique_ptr<render::SceneRenderer> renderer =
            render::SceneRenderer::createReleasingTransforms(*test::testHost(), &s, settings, &error);
        ASSERT_TRUE(renderer) << error;
        EXPECT_TRUE(s.instanceSets[0].transforms.empty());
        EXPECT_EQ(s.instanceSets[0].name, loaded.instanceSets[0].name);
        render::FrameParams frame;
        render::RenderedImage image;
        ASSERT_TRUE(renderer->frameFromSettings(&frame, &error)) << error;
        ASSERT_TRUE(renderer->renderFrame(frame, &image, nullptr, &error)) << error;
        EXPECT_EQ(image.nonFiniteValues, 0u);
        if (farTier) EXPECT_GT(renderer->counts().impostors, 0u);
        const test::AovError e =
            test::aovError(bench::aovPlanesOf(image.aov, 0), *casters, bench::aovLightOf(render::createdLights(settings).front()), 1e-3);
        std::printf("far tier %s: foliage %zu px MAE %.4f (V %.3f, exact %.3f); shadowed ground %zu px MAE %.4f (V %.3f, exact %.3f); %zu impostors\n",
                    farTier ? "on" : "off", e.foliage.pixels, e.foliage.meanAbsolute, e.foliage.meanRendered, e.foliage.meanExact,
                    e.receiverShadowed.pixels, e.receiverShadowed.meanAbsolute, e.receiverShadowed.meanRendered,
                    e.receiverShadowed.meanExact, size_t(renderer->counts().impostors));
        EXPECT_GT(e.foliage.pixels, size_t(96 * 72 / 10));
        EXPECT_GT(e.receiverShadowed.pixels, size_t(96 * 72 / 20));
        EXPECT_LT(e.foliage.meanAbsolute, 0.1);
        EXPECT_NEAR(e.foliage.meanRendered, e.foliage.meanExact, 0.05);
        EXPECT_NEAR(e.receiverShadowed.meanRendered, e.receiverShadowed.meanExact, 0.05);
    }
}

// ---- bad transforms, by JSON path ----
namespace {

// A one-triangle mesh drawn by node 0 through EXT_mesh_gpu_instancing with the given per-instance
// attributes (an empty one absent).
std::filesystem::path writeTriangleInstances(const std::string& name, const std::vector<float>& translation,
                                             const std::vector<float>& rotation, const std::vector<float>& scale) {
    test::GltfBuilder b;
    test::MeshData tri;
    tri.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    tri.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
    tri.indices = {0, 1, 2};
    const int mesh = b.mesh("leaf", tri.attributes(b), b.indices(tri.indices), -1);
    json attributes = json::object();
    const std::pair<const char*, const std::vector<float>*> parts[3] = {{"TRANSLATION", &translation}, {"ROTATION", &rotation}, {"SCALE", &scale}};
    for (const auto& [name, values] : parts) {
        if (values->empty()) continue;
        const bool quaternion = std::string(name) == "ROTATION";
        const int a = b.floats(*values, quaternion ? "VEC4" : "VEC3", quaternion ? 4 : 3);
        b.doc["accessors"][size_t(a)].erase("min");  // bounds of non-finite values would be JSON null
        b.doc["accessors"][size_t(a)].erase("max");
        attributes[name] = a;
    }
    b.node({{"mesh", mesh}, {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", attributes}}}}}}, true);
    b.doc["extensionsUsed"] = json::array({"EXT_mesh_gpu_instancing"});
    return b.write(test::processTempDir(), name, true);
}

// The triangle drawn by node 0 and by node 1 = `badNode` (with the mesh added), both roots.
std::filesystem::path writeTriangleNodes(const std::string& name, const json& badNode) {
    test::GltfBuilder b;
    test::MeshData tri;
    tri.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    tri.indices = {0, 1, 2};
    const int mesh = b.mesh("leaf", tri.attributes(b), b.indices(tri.indices), -1);
    b.node({{"mesh", mesh}}, true);
    json n = badNode;
    n["mesh"] = mesh;
    b.node(n, true);
    return b.write(test::processTempDir(), name, true);
}

void expectRefused(const std::filesystem::path& file, const std::string& jsonPath, const std::string& what) {
    const std::string error = loadError(file);
    ASSERT_EQ(error.rfind(file.string() + ": ", 0), 0u) << error;
    const std::string problem = error.substr(file.string().size());
    EXPECT_TRUE(problem.find(jsonPath + ": ") != std::string::npos || problem.find(jsonPath + " (accessor ") != std::string::npos) << error;
    EXPECT_NE(problem.find(what), std::string::npos) << error;
    EXPECT_EQ(problem.find("nan"), std::string::npos) << error;
    EXPECT_EQ(problem.find("inf"), std::string::npos) << error;
}

}  // namespace

TEST(GltfInstancingChecks, BadInstanceTransformsAreRefusedByTheirJsonPath) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const std::string at = "nodes[0].extensions.EXT_mesh_gpu_instancing.attributes.";
    expectRefused(writeTriangleInstances("not-a-number-t.glb", {0, 0, 0, 1, 0, 0, 2, nan, 0}, {}, {}), at + "TRANSLATION[2]",
                  "component 1 is not a finite number");
    expectRefused(writeTriangleInstances("overflow-s.glb", {0, 0, 0, 1, 0, 0, 2, 0, 0}, {}, {1, 1, 1, inf, 1, 1, 1, 1, 1}), at + "SCALE[1]",
                  "component 0 is not a finite number");
    expectRefused(writeTriangleInstances("zero-s.glb", {0, 0, 0, 1, 0, 0, 2, 0, 0}, {}, {1, 1, 1, 1, 1, 1, 1, 0, 1}), at + "SCALE[2]",
                  "has a zero component");
    expectRefused(writeTriangleInstances("zero-q.glb", {0, 0, 0, 1, 0, 0, 2, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1}, {}),
                  at + "ROTATION[1]", "not a rotation");
    expectRefused(writeTriangleInstances("not-a-number-q.glb", {}, {0, 0, 0, 1, 0, 0, 0, 1, 0, nan, 0, 1}, {}), at + "ROTATION[2]",
                  "component 1 is not a finite number");
    // A scale past single precision: finite in the file's doubles, not in the scene's floats.
    expectRefused(writeTriangleNodes("huge-scale.glb", {{"scale", {1e39, 1e39, 1e39}}}), "nodes[1]", "not finite in single precision");
}

TEST(GltfInstancingChecks, BadNodeTransformsAndGraphsAreRefusedByTheirJsonPath) {
    expectRefused(writeTriangleNodes("zero-node-scale.glb", {{"scale", {1.0, 0.0, 1.0}}}), "nodes[1].scale", "has a zero component");
    expectRefused(writeTriangleNodes("zero-node-q.glb", {{"rotation", {0.0, 0.0, 0.0, 0.0}}}), "nodes[1].rotation", "not a rotation");
    expectRefused(writeTriangleNodes("singular.glb", {{"matrix", {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}}}), "nodes[1].matrix",
                  "singular");
    expectRefused(writeTriangleNodes("cycle.glb", {{"children", {1}}}), "nodes[1].children[0]", "cycle in the node hierarchy");
    // A 2^40 node-graph bomb with no mesh on the way (only the last node draws): refused, not walked.
    test::GltfBuilder bomb;
    test::MeshData tri;
    tri.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    tri.indices = {0, 1, 2};
    const int bombMesh = bomb.mesh("leaf", tri.attributes(bomb), bomb.indices(tri.indices), -1);
    for (int n = 0; n < 40; ++n) bomb.node({{"children", json::array({n + 1, n + 1})}}, n == 0);
    bomb.node({{"mesh", bombMesh}}, false);
    const std::string bombError = loadError(bomb.write(test::processTempDir(), "bomb.glb", true));
    EXPECT_NE(bombError.find("node visits"), std::string::npos) << bombError;
    // An instance accessor that runs past its buffer view.
    test::GltfBuilder b;
    const int mesh = b.mesh("leaf", tri.attributes(b), b.indices(tri.indices), -1);
    const int t = b.floats({0, 0, 0, 1, 0, 0}, "VEC3", 3);
    b.doc["accessors"][size_t(t)]["count"] = 5;
    b.node({{"mesh", mesh}, {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", t}}}}}}}}, true);
    b.doc["extensionsUsed"] = json::array({"EXT_mesh_gpu_instancing"});
    expectRefused(b.write(test::processTempDir(), "past-view.glb", true), "nodes[0].extensions.EXT_mesh_gpu_instancing.attributes.TRANSLATION",
                  "run past the end of bufferView");
}

// glTF allows mirrors: a negative scale is kept as it is (determinant < 0), the object once.
TEST(GltfInstancingChecks, ANegativeScaleIsAMirroredInstanceKept) {
    const scene::Scene s =
        loadInstanced(writeTriangleInstances("mirror.glb", {0, 0, 0, 3, 0, 0, 6, 0, 0}, {}, {1, 1, 1, -1, 1, 1, 1, -2, 1}));
    ASSERT_EQ(s.instanceSets.size(), 1u);
    ASSERT_EQ(s.instanceSets[0].transforms.size(), 3u);
    EXPECT_GT(glm::determinant(glm::mat3(s.instanceSets[0].transforms[0])), 0.f);
    EXPECT_FLOAT_EQ(glm::determinant(glm::mat3(s.instanceSets[0].transforms[1])), -1.f);
    EXPECT_FLOAT_EQ(glm::determinant(glm::mat3(s.instanceSets[0].transforms[2])), -2.f);
    EXPECT_EQ(vertexCount(s), 3u);
}
