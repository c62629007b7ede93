// Forests through the sample renderer (issue 13, phase B):
//  * glTF instancing: the same forest written with node instancing and with EXT_mesh_gpu_instancing
//    loads (LoadOptions::keepInstances) as one tree asset drawn N times, and renders the same
//    picture; the flattened load (every instance a world-space copy) renders it too, within the
//    tolerance of the light map's folding;
//  * memory: the renderer's and Canopy's geometry bytes do not grow with the instance count (only
//    the instance records and Canopy's instance ring do);
//  * stability: instance transforms with zero, negative and huge scale, 10,000 instances 1e4 m from
//    the origin, a camera inside a crown: the frame renders, validation stays clean and no pixel
//    is NaN or infinite (RenderedImage::nonFiniteValues, counted before the readback clears them);
//  * the runner: `canopy render --forest K` and `canopy bake --forest K` (K trees from a few
//    instanced assets, counted in the classification table; one bake per asset), bad values refused.
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "gltf_test_assets.h"
#include "image_io.h"
#include "render_frame.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;
using test::json;

namespace {

scene::Scene load(const std::filesystem::path& path, bool keepInstances) {
    gltf::LoadOptions options;
    options.keepInstances = keepInstances;
    scene::Scene s;
    std::string error;
    EXPECT_EQ(gltf::loadScene(path.string(), options, &s, &error), Result::Success) << error;
    return s;
}

render::RenderSettings forestSettings() {
    return test::directForestView(96, 72, glm::vec3(14.f, 9.f, 16.f), glm::vec3(0.f, 2.5f, 0.f), 256);
}

using Frame = test::RenderedFrame;
Frame renderOrFail(const scene::Scene& scene, const render::RenderSettings& settings) { return test::renderFrameOrFail(scene, settings); }

// Fraction of channel values differing by more than `tolerance`.
double differingFraction(const render::RenderedImage& a, const render::RenderedImage& b, float tolerance) {
    if (a.rgba.size() != b.rgba.size() || a.rgba.empty()) return 1.0;
    size_t n = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) n += std::abs(a.rgba[i] - b.rgba[i]) > tolerance;
    return double(n) / double(a.rgba.size());
}

size_t coveredPixels(const render::RenderedImage& img) {
    size_t n = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) n += img.rgba[i] > 0.5f;
    return n;
}

}  // namespace

TEST(GltfInstancing, NodeAndGpuInstancingAreOneAssetAndTheSamePicture) {
    CANOPY_REQUIRE_DEVICE();
    const std::vector<test::Placement> trees = test::gridPlacements(3);
    const auto dir = test::processTempDir();
    const scene::Scene byNodes = load(test::writeInstancedForest(dir, "nodes.glb", false, trees), true);
    const scene::Scene byExtension = load(test::writeInstancedForest(dir, "gpu.glb", true, trees), true);
    for (const scene::Scene* s : {&byNodes, &byExtension}) {
        ASSERT_EQ(s->instanceSets.size(), 1u) << "trunk and leaves placed alike: one tree asset";
        EXPECT_EQ(s->instanceSets[0].transforms.size(), trees.size());
        EXPECT_EQ(s->primitives.size(), 3u) << "trunk and leaves once, the ground";
        EXPECT_EQ(s->leaves.size(), 300u) << "the asset's leaves, shared by its instances";
        size_t instanced = 0;
        for (const scene::Primitive& p : s->primitives) instanced += p.instanceSet == 0;
        EXPECT_EQ(instanced, 2u);
    }
    const Frame a = renderOrFail(byNodes, forestSettings());
    const Frame b = renderOrFail(byExtension, forestSettings());
    EXPECT_EQ(a.stats.features.find("self_shadowing")->enabled, true);
    EXPECT_GT(coveredPixels(a.image), size_t(96 * 72 / 4));
    EXPECT_LE(differingFraction(a.image, b.image, 1e-4f), 0.0) << "the same transforms, the same picture";
    // The flattened load draws every instance as a copy: the same picture within the light map's
    // folding (object -> light in double per instance against world positions in float) and of the
// vertex positions (object -> world on the GPU in float against the loader's in double).
    const scene::Scene flat = load(test::writeInstancedForest(dir, "flat.glb", true, trees), false);
    EXPECT_TRUE(flat.instanceSets.empty());
    EXPECT_EQ(flat.leaves.size(), 300u * trees.size());
    const Frame c = renderOrFail(flat, forestSettings());
    // Measured: 0.50% of the channel values differ by more than 0.02, 0.17% by more than 0.2 (edge
    // pixels whose coverage flips with the last bit of a vertex position computed either way).
    EXPECT_LE(differingFraction(a.image, c.image, 0.02f), 0.01);
    EXPECT_LE(differingFraction(a.image, c.image, 0.2f), 0.004);
}

using ResourceBytes = std::map<std::string, uint64_t>;

ResourceBytes resourceBytes(const Frame& f) {
    ResourceBytes bytes;
    for (const render::ResourceUse& r : f.stats.features.resources) bytes[r.name] = r.bytes;
    return bytes;
}

// Between a scene and the same scene with `growth` times the instances: only the instance records
// (the renderer's and Canopy's ring) grow, every other resource (vertices, indices, maps) is the same.
void expectOnlyInstanceBytesGrow(const ResourceBytes& small, const ResourceBytes& large, uint64_t growth) {
    ASSERT_EQ(small.size(), large.size());
    size_t geometryEntries = 0;
    for (const auto& [name, bytes] : small) {
        ASSERT_TRUE(large.count(name)) << name;
        const bool perInstance = name == "renderer.instances" || name == "canopy.light_pass.instance_ring";
        if (perInstance) {
            EXPECT_GT(large.at(name), growth / 2 * bytes) << name << " grows with the instances";
            continue;
        }
        EXPECT_EQ(large.at(name), bytes) << name;
        geometryEntries += name.find("vertices") != std::string::npos;
    }
    EXPECT_GE(geometryEntries, 2u) << "the renderer's and Canopy's vertex buffers are among the entries compared";
}

// A normal-mapped quad drawn by three nodes (as is, turned a quarter about +Y, mirrored in x): drawn
// instanced, each instance's tangent frame turns with it (and a mirror flips its handedness) as the
// flattened load's world-space copies have it, so both loads shade alike; the tilted normal map
// changes the Lambert term, so a frame left unturned would show.
TEST(GltfInstancing, NormalMappedInstancesShadeAsTheirFlattenedCopies) {
    CANOPY_REQUIRE_DEVICE();
    test::GltfBuilder b;
    test::MeshData quad;
    quad.positions = {-1, 0, -1, -1, 0, 1, 1, 0, 1, 1, 0, -1};
    quad.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
    quad.uvs = {0, 0, 0, 1, 1, 1, 1, 0};
    quad.indices = {0, 1, 2, 0, 2, 3};
    // One texel, a normal tilted 40 degrees towards +u +v (the bitangent's share shows the handedness),
    // encoded as (n + 1) / 2.
    const float tilt = 40.f * 3.14159265f / 180.f, along = std::sin(tilt) * std::sqrt(0.5f);
    const auto encode = [](float v) { return uint8_t(std::lround(127.5f * (v + 1.f))); };
    const std::vector<uint8_t> texel = {encode(along), encode(along), encode(std::cos(tilt)), 255};
    const int normalMap = b.embeddedPngTexture(test::encodePng(1, 1, texel));
    const int material = b.material({{"name", "stone"},
                                     {"normalTexture", {{"index", normalMap}}},
                                     {"pbrMetallicRoughness", {{"baseColorFactor", {0.6, 0.6, 0.6, 1.0}}}}});
    const int mesh = b.mesh("stone", quad.attributes(b), b.indices(quad.indices), material);
    const float s = std::sqrt(0.5f);
    b.node({{"mesh", mesh}, {"translation", {-3.0, 0.0, 0.0}}}, true);
    b.node({{"mesh", mesh}, {"translation", {0.0, 0.0, 0.0}}, {"rotation", {0.0, s, 0.0, s}}}, true);
    b.node({{"mesh", mesh}, {"translation", {3.0, 0.0, 0.0}}, {"scale", {-1.0, 1.0, 1.0}}}, true);
    const std::filesystem::path path = b.write(test::processTempDir(), "normal-mapped-instances.glb", true);
    const scene::Scene instanced = load(path, true), flat = load(path, false);
    ASSERT_EQ(instanced.instanceSets.size(), 1u);
    ASSERT_EQ(instanced.instanceSets[0].transforms.size(), 3u);
    ASSERT_TRUE(flat.instanceSets.empty());
    render::RenderSettings settings;
    settings.width = 96;
    settings.height = 48;
    settings.lighting = render::Lighting::Baseline;
    settings.terms = render::Terms::Direct;
    settings.cameraPosition = glm::vec3(0.f, 6.f, 3.f);
    settings.cameraTarget = glm::vec3(0.f, 0.f, 0.f);
    settings.lightDirection = glm::vec3(-1.f, -1.f, 0.3f);
    const Frame a = renderOrFail(instanced, settings), c = renderOrFail(flat, settings);
    EXPECT_TRUE(a.stats.features.find("normal_maps")->enabled);
    EXPECT_GT(coveredPixels(a.image), size_t(96 * 48 / 10));
    // Measured: no channel value differs by more than 1e-3 (the same frame, computed per instance or per copy).
    EXPECT_LE(differingFraction(a.image, c.image, 1e-3f), 0.002) << "instanced and flattened normal-mapped quads shade alike";
}

// A flat receiver quad (normal +Y) drawn by three nodes, each a child turning it under a parent
// that scales it unevenly and moves it, one parent a mirror (det < 0): object -> world is T S R, so
// the normal is not the rows' image of +Y. Every pixel inside a quad is Lambert,
// albedo (ambient + light max(0, n.l)), with n the inverse transpose of the instance's 3x3 times +Y,
// computed here in double from the file's numbers. The renderer derives its normals from the rows'
// cofactors; the rows themselves (n.l 0.38 / 0.24 / 0.55 instead of 0.77 / 0.68 / 0.77) or the
// mirror's cofactors unsigned (n.l < 0) miss by far more than the tolerance.
TEST(GltfInstancing, RotatedScaledAndMirroredInstancesAreLambert) {
    CANOPY_REQUIRE_DEVICE();
    struct Placement {
        glm::dvec3 at, scale;
        glm::dvec3 axis;
        double degrees;
    };
    const Placement placements[3] = {{{-4.0, 0.0, 0.0}, {2.0, 1.0, 0.6}, {0.0, 0.0, 1.0}, 30.0},
                                     {{0.0, 0.0, 0.0}, {0.7, 1.0, 1.8}, {1.0, 0.0, 0.0}, 35.0},
                                     {{4.0, 0.0, 0.0}, {-1.6, 1.0, 1.0}, {0.0, 0.0, 1.0}, -25.0}};
    test::GltfBuilder b;
    test::MeshData quad;
    quad.positions = {-1, 0, -1, -1, 0, 1, 1, 0, 1, 1, 0, -1};
    quad.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
    quad.indices = {0, 1, 2, 0, 2, 3};
    const glm::dvec3 albedo(0.5, 0.4, 0.3);
    const int material = b.material({{"name", "slab"}, {"pbrMetallicRoughness", {{"baseColorFactor", {albedo.r, albedo.g, albedo.b, 1.0}}}}});
    const int mesh = b.mesh("slab", quad.attributes(b), b.indices(quad.indices), material);
    glm::dmat3 linear[3];
    for (int k = 0; k < 3; ++k) {
        const Placement& p = placements[k];
        const double half = glm::radians(p.degrees) / 2.0;
        const glm::dvec3 q = std::sin(half) * p.axis;
        const int child = b.node({{"mesh", mesh}, {"rotation", {q.x, q.y, q.z, std::cos(half)}}}, false);
        b.node({{"translation", {p.at.x, p.at.y, p.at.z}}, {"scale", {p.scale.x, p.scale.y, p.scale.z}}, {"children", {child}}}, true);
        linear[k] = glm::dmat3(glm::scale(glm::dmat4(1.0), p.scale) * glm::rotate(glm::dmat4(1.0), glm::radians(p.degrees), p.axis));
    }
    const scene::Scene s = load(b.write(test::processTempDir(), "turned-scaled-mirrored.glb", true), true);
    ASSERT_EQ(s.instanceSets.size(), 1u);
    ASSERT_EQ(s.instanceSets[0].transforms.size(), 3u);
    EXPECT_LT(glm::determinant(glm::mat3(s.instanceSets[0].transforms[2])), 0.f) << "the third instance is a mirror";
    render::RenderSettings settings;
    settings.width = 128;
    settings.height = 64;
    settings.lighting = render::Lighting::Baseline;
    settings.aovs = true;
    settings.cameraPosition = glm::vec3(0.f, 14.f, 6.f);
    settings.cameraTarget = glm::vec3(0.f, 0.f, 0.f);
    settings.lightDirection = glm::vec3(-0.3f, -1.f, 0.45f);
    const glm::dvec3 toLight = -glm::normalize(glm::dvec3(settings.lightDirection));
    const Frame f = renderOrFail(s, settings);
    const render::AovImages& aov = f.image.aov;
    ASSERT_EQ(aov.position.size(), size_t(128 * 64 * 4));
    size_t inside[3] = {0, 0, 0};
    double worst = 0.0;
    for (size_t i = 0; i < size_t(128 * 64); ++i) {
        if (aov.position[4 * i + 3] != 3.f) continue;  // receivers
        const glm::dvec3 world(aov.position[4 * i], aov.position[4 * i + 1], aov.position[4 * i + 2]);
        const int k = world.x < -2.0 ? 0 : world.x > 2.0 ? 2 : 1;
        const glm::dvec3 object = glm::inverse(linear[k]) * (world - placements[k].at);
        if (std::abs(object.x) > 0.8 || std::abs(object.z) > 0.8) continue;  // not the quad's edge pixels
        const glm::dvec3 n = glm::normalize(glm::transpose(glm::inverse(linear[k])) * glm::dvec3(0.0, 1.0, 0.0));
        const glm::dvec3 expected =
            albedo * (glm::dvec3(settings.ambientColor) + glm::dvec3(settings.lightColor) * std::max(0.0, glm::dot(n, toLight)));
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(f.image.rgba[4 * i + size_t(c)]) - expected[c]));
        ++inside[k];
    }
    for (int k = 0; k < 3; ++k) EXPECT_GT(inside[k], 40u) << "instance " << k << " in view";
    // Measured: 7.8e-8 at most (74, 84 and 126 pixels inside).
    EXPECT_LE(worst, 1e-3) << "every pixel inside a quad is Lambert with the inverse-transposed normal; worst channel error " << worst
                          << ", pixels " << inside[0] << " " << inside[1] << " " << inside[2];
}

TEST(ForestRender, GeometryBytesDoNotGrowWithTheInstanceCount) {
    CANOPY_REQUIRE_DEVICE();
    ResourceBytes bytes[2];
    const uint32_t counts[2] = {10, 1000};
    for (int k = 0; k < 2; ++k) {
        scene::ProceduralForestParams params;
        params.treeCount = counts[k];
        params.tree.leafCount = 100;
        const scene::Scene forest = scene::makeProceduralForest(params);
        render::RenderSettings s = forestSettings();
        s.width = 32;
        s.height = 24;
        const Frame f = renderOrFail(forest, s);
        bytes[k] = resourceBytes(f);
        EXPECT_EQ(f.stats.features.find("self_shadowing")->enabled, true);
    }
    expectOnlyInstanceBytesGrow(bytes[0], bytes[1], 100);
}

// The same through glTF files: 9 and 144 placements of one tree, by nodes and by EXT_mesh_gpu_instancing.
TEST(GltfInstancing, GeometryBytesDoNotGrowWithTheInstanceCount) {
    CANOPY_REQUIRE_DEVICE();
    const auto dir = test::processTempDir();
    for (const bool gpuInstancing : {false, true}) {
        SCOPED_TRACE(gpuInstancing ? "EXT_mesh_gpu_instancing" : "node instancing");
        ResourceBytes bytes[2];
        const int rows[2] = {3, 12};
        for (int k = 0; k < 2; ++k) {
            const std::string name = std::string(gpuInstancing ? "gpu-" : "nodes-") + std::to_string(rows[k]) + ".glb";
            const scene::Scene s = load(test::writeInstancedForest(dir, name, gpuInstancing, test::gridPlacements(rows[k])), true);
            ASSERT_EQ(s.instanceSets.size(), 1u);
            ASSERT_EQ(s.instanceSets[0].transforms.size(), size_t(rows[k] * rows[k]));
            render::RenderSettings settings = forestSettings();
            settings.width = 32;
            settings.height = 24;
            bytes[k] = resourceBytes(renderOrFail(s, settings));
        }
        expectOnlyInstanceBytesGrow(bytes[0], bytes[1], 16);
    }
}

// ---- stability through the renderer (docs/stability-cases.md) ----
TEST(ForestRender, ZeroNegativeAndHugeScalesRenderWithoutNaN) {
    CANOPY_REQUIRE_DEVICE();
    scene::ProceduralForestParams params;
    params.treeCount = 9;
    params.tree.leafCount = 200;
    params.assets = 1;
    scene::Scene forest = scene::makeProceduralForest(params);
    std::vector<glm::mat4>& t = forest.instanceSets[0].transforms;
    t[1] = glm::scale(t[1], glm::vec3(0.f));                  // flattened to a point
    t[2] = glm::scale(t[2], glm::vec3(1.f, 0.f, 1.f));        // flattened to a plane
    t[3] = glm::scale(t[3], glm::vec3(-1.f, 1.f, 1.f));       // mirrored
    t[4] = glm::scale(t[4], glm::vec3(-1.f, -1.f, -1.f));     // point reflection
    t[5] = glm::scale(t[5], glm::vec3(1e6f));                 // huge
    for (render::Lighting lighting : {render::Lighting::Canopy, render::Lighting::Baseline}) {
        render::RenderSettings s = forestSettings();
        s.lighting = lighting;
        s.terms = render::Terms::Complete;
        s.aovs = true;
        const Frame f = renderOrFail(forest, s);
        EXPECT_GT(coveredPixels(f.image), 0u);
    }
}

TEST(ForestRender, TenThousandInstancesFarFromTheOrigin) {
    CANOPY_REQUIRE_DEVICE();
    scene::ProceduralForestParams params;
    params.treeCount = 10000;
    params.spacing = 5.f;
    params.tree.leafCount = 20;
    scene::Scene forest = scene::makeProceduralForest(params);
    const glm::vec3 offset(1e4f, 0.f, -1e4f);
    for (scene::InstanceSet& set : forest.instanceSets)
        for (glm::mat4& m : set.transforms) m = glm::translate(glm::mat4(1.f), offset) * m;
    for (scene::Primitive& p : forest.primitives)
        if (p.instanceSet < 0)
            for (glm::vec3& v : p.positions) v += offset;
    render::RenderSettings s = forestSettings();
    s.aovs = true;
    s.shadowDistance = 80.f;
    s.cameraPosition = offset + glm::vec3(3.f, 2.f, 12.f);
    s.cameraTarget = offset + glm::vec3(0.f, 3.f, 0.f);
    const Frame f = renderOrFail(forest, s);
    EXPECT_GT(coveredPixels(f.image), size_t(96 * 72 / 2));
    // The AOV positions are where the trees are, and some receivers are shadowed by them.
    size_t shadowedGround = 0, nearOffset = 0;
    const render::AovImages& a = f.image.aov;
    for (uint32_t y = 0; y < a.height; ++y)
        for (uint32_t x = 0; x < a.width; ++x) {
            const float* p = &a.position[(size_t(y) * a.width + x) * 4];
            if (p[3] == 0.f) continue;
            nearOffset += std::abs(p[0] - offset.x) < 400.f && std::abs(p[2] - offset.z) < 400.f;
            shadowedGround += p[3] == 3.f && a.v(x, y) < 0.9f;
        }
    EXPECT_GT(nearOffset, size_t(96 * 72 / 2));
    EXPECT_GT(shadowedGround, 10u);
}

TEST(ForestRender, CameraInsideACrown) {
    CANOPY_REQUIRE_DEVICE();
    scene::ProceduralForestParams params;
    params.treeCount = 4;
    params.tree.leafCount = 1500;
    const scene::Scene forest = scene::makeProceduralForest(params);
    const glm::vec3 centre(forest.instanceSets[0].transforms[0] * glm::vec4(0.f, 3.9f, 0.f, 1.f));
    render::RenderSettings s = forestSettings();
    s.terms = render::Terms::Complete;
    s.aovs = true;
    s.cameraPosition = centre;
    s.cameraTarget = centre + glm::vec3(1.f, 0.1f, 0.3f);
    const Frame f = renderOrFail(forest, s);
    EXPECT_GT(coveredPixels(f.image), size_t(96 * 72 / 2)) << "leaves all around";
}

// ---- the runner: `canopy render --forest K` and `canopy bake --forest K` (issue 13, item 4) ----
#ifdef CANOPY_RUNNER_PATH
namespace {

struct TableRow {
    std::string surface;
    size_t triangles = 0, instances = 0;
};

// The rows of the classification table the runner prints on stderr ("<prefix>mesh material
// triangles instances class reason"): the class token and the two numbers before it.
std::vector<TableRow> classificationRows(const std::string& stderrText) {
    std::vector<TableRow> rows;
    std::istringstream lines(stderrText);
    for (std::string line; std::getline(lines, line);) {
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string word; words >> word;) w.push_back(word);
        for (size_t k = 2; k < w.size(); ++k)
            if ((w[k] == "foliage" || w[k] == "occluder" || w[k] == "receiver") &&
                w[k - 1].find_first_not_of("0123456789") == std::string::npos &&
                w[k - 2].find_first_not_of("0123456789") == std::string::npos) {
                rows.push_back({w[k], std::stoul(w[k - 2]), std::stoul(w[k - 1])});
                break;
            }
    }
    return rows;
}

size_t sumOf(const std::vector<TableRow>& rows, const char* surface, size_t TableRow::*field) {
    size_t sum = 0;
    for (const TableRow& r : rows) sum += r.surface == surface ? r.*field : 0;
    return sum;
}

}  // namespace

// K trees from a few assets: the table's foliage rows are drawn K times in all, the summary says so,
// the picture has leaves, the features JSON is written, and validation stays clean.
TEST(RunnerForest, RendersKTreesFromAFewInstancedAssets) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "forest.png").string(), features = (dir / "forest-features.json").string();
    std::string err;
    ASSERT_EQ(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render --forest 11 --forest-spacing 5 --forest-assets 3 "
                                   "--leaves 300 --bake-resolution 64 --light-map-size 256 --width 96 --height 72 -o " + png +
                                   " --features-json " + features + " --validation",
                               &err),
              0)
        << err;
    const std::vector<TableRow> rows = classificationRows(err);
    size_t foliageRows = 0;
    for (const TableRow& r : rows) foliageRows += r.surface == "foliage";
    EXPECT_EQ(foliageRows, 3u) << err;                                    // three tree assets ...
    EXPECT_EQ(sumOf(rows, "foliage", &TableRow::instances), 11u) << err;  // ... drawn 11 times
    EXPECT_EQ(sumOf(rows, "occluder", &TableRow::instances), 11u) << err; // a trunk each
    EXPECT_EQ(sumOf(rows, "receiver", &TableRow::instances), 1u) << err;  // one ground
    EXPECT_NE(err.find("3 tree asset(s) drawn 11 times"), std::string::npos) << err;
    EXPECT_NE(err.find("trees=11"), std::string::npos) << err;
    EXPECT_EQ(err.find("nan"), std::string::npos) << err;
    // Baked once per asset: the leaves of the three assets, not of the eleven trees.
    const size_t assetLeaves = sumOf(rows, "foliage", &TableRow::triangles) / 2;  // the procedural leaves are quads
    EXPECT_NE(err.find("baked ambient of " + std::to_string(assetLeaves) + " leaves"), std::string::npos) << err;
    uint32_t w = 0, h = 0;
    std::vector<uint8_t> rgba;
    ASSERT_TRUE(image::readPng(png, &w, &h, &rgba, &err)) << err;
    ASSERT_EQ(size_t(w) * h * 4, rgba.size());
    size_t green = 0;
    for (size_t i = 0; i < rgba.size(); i += 4) green += rgba[i + 1] > rgba[i] + 20 && rgba[i + 1] > rgba[i + 2] + 20;
    EXPECT_GT(green, size_t(w) * h / 100) << "leaf pixels";  // eleven sparse 300-leaf crowns over a 20 m ground
    std::ifstream in(features);
    const json doc = json::parse(in, nullptr, /*allow_exceptions*/ false);
    ASSERT_FALSE(doc.is_discarded()) << features;
    EXPECT_TRUE(doc["features"]["self_shadowing"]["enabled"].get<bool>());
}

// `canopy bake --forest K` bakes each tree asset once: its report lists the assets' leaves.
TEST(RunnerForest, BakeTakesTheForestAndBakesEachAssetOnce) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const std::string report = (dir / "forest-bake.json").string();
    std::string err;
    ASSERT_EQ(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " bake --forest 9 --forest-assets 2 --leaves 200 "
                                   "--resolution 64 --validation --report " + report,
                               &err),
              0)
        << err;
    const std::vector<TableRow> rows = classificationRows(err);
    EXPECT_EQ(sumOf(rows, "foliage", &TableRow::instances), 9u) << err;
    std::ifstream in(report);
    const json doc = json::parse(in, nullptr, /*allow_exceptions*/ false);
    ASSERT_FALSE(doc.is_discarded()) << report;
    EXPECT_EQ(doc["leaves"].get<size_t>(), sumOf(rows, "foliage", &TableRow::triangles) / 2) << err;
    EXPECT_NE(doc["scene"].get<std::string>().find("trees=9"), std::string::npos);
}

// `canopy bake IN.glb -o OUT.glb` of an instanced tree bakes the asset once, and the file keeps its
// instancing: no mesh is split per instance, every instance draws the one baked mesh.
TEST(RunnerForest, BakedGltfKeepsItsInstancesSharingOneBake) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    for (const bool gpuInstancing : {false, true}) {
        SCOPED_TRACE(gpuInstancing ? "EXT_mesh_gpu_instancing" : "node instancing");
        const std::string name = gpuInstancing ? "bake-gpu" : "bake-nodes";
        const std::filesystem::path in = test::writeInstancedForest(dir, name + ".glb", gpuInstancing, test::gridPlacements(3));
        const std::filesystem::path out = dir / (name + "-baked.glb");
        std::string err;
        ASSERT_EQ(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " bake " + in.string() + " -o " + out.string() +
                                       " --resolution 64 --validation",
                                   &err),
                  0)
            << err;
        EXPECT_NE(err.find(": 300 leaves"), std::string::npos) << "one asset's leaves baked\n" << err;
        EXPECT_EQ(test::readGltfJson(out)["meshes"].size(), test::readGltfJson(in)["meshes"].size()) << "no mesh split";
        const scene::Scene baked = load(out, true);
        ASSERT_EQ(baked.instanceSets.size(), 1u);
        EXPECT_EQ(baked.instanceSets[0].transforms.size(), 9u);
        EXPECT_TRUE(baked.hasBakedAmbient());
    }
}

// A forest in the wind: every instance posed in its own frame (the wind turned into it), in the main
// pass and in Canopy's light pass; --save-posed writes that pose (flattened), so the written scene
// rendered at rest is the picture rendered in the wind (albedo only: the geometry alone).
TEST(RunnerForest, SavePosedForestIsThePoseRendered) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const std::string view = " --width 160 --height 120 --terms none --camera-pos 12,6,16 --camera-target 0,3,0";
    const std::string windy = (dir / "forest-wind.png").string(), still = (dir / "forest-still.png").string(),
                      posed = (dir / "forest-posed.glb").string(), posedPng = (dir / "forest-posed.png").string();
    const std::string forest = std::string(CANOPY_RUNNER_PATH) + " render --forest 9 --leaves 400";
    std::string err;
    ASSERT_EQ(test::runCommand(forest + " --wind 2,30 --time 1.3 --validation --save-posed " + posed + " -o " + windy + view, &err), 0)
        << err;
    ASSERT_EQ(test::runCommand(forest + " -o " + still + view, &err), 0) << err;
    ASSERT_EQ(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render " + posed + " -o " + posedPng + view, &err), 0) << err;
    std::vector<uint8_t> images[3];
    for (int k = 0; k < 3; ++k) {
        uint32_t w = 0, h = 0;
        ASSERT_TRUE(image::readPng(k == 0 ? windy : k == 1 ? posedPng : still, &w, &h, &images[k], &err)) << err;
        ASSERT_EQ(images[k].size(), size_t(160 * 120 * 4));
    }
    const auto differing = [](const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
        size_t n = 0;
        for (size_t i = 0; i < a.size(); i += 4)
            n += std::max({std::abs(a[i] - b[i]), std::abs(a[i + 1] - b[i + 1]), std::abs(a[i + 2] - b[i + 2])}) > 8;
        return double(n) / double(a.size() / 4);
    };
    // Measured: 0 to 1 pixel of 19,200 (a leaf edge rounded either way); the wind moves 16 % of them.
    EXPECT_LE(differing(images[0], images[1]), 0.001) << "the written pose is the rendered one";
    EXPECT_GE(differing(images[0], images[2]), 0.05) << "the wind moved the trees";
}

// Bad forest options are refused by name, before any work, with nothing written.
TEST(RunnerForest, BadForestOptionsAreRefusedByNameWithNothingWritten) {
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "bad-forest.png").string(), report = (dir / "bad-forest.json").string();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--forest 0", "--forest"},
        {"--forest -4", "--forest"},
        {"--forest many", "--forest"},
        {"--forest 2.5", "--forest"},
        {"--forest 100001", "--forest"},
        {"--forest 4 --forest-spacing 0", "--forest-spacing"},
        {"--forest 4 --forest-spacing -3", "--forest-spacing"},
        {"--forest 4 --forest-spacing wide", "--forest-spacing"},
        {"--forest 4 --forest-spacing nan", "--forest-spacing"},
        {"--forest 4 --forest-spacing inf", "--forest-spacing"},
        {"--forest 4 --forest-assets 0", "--forest-assets"},
        {"--forest-spacing 4", "--forest-spacing"},  // without --forest
        {"--forest-assets 2", "--forest-assets"},
    };
    for (const auto& [args, named] : cases) {
        for (const std::string& command : {std::string(" render -o ") + png + " --width 8 --height 8 ",
                                           std::string(" bake --resolution 16 --report ") + report + " "}) {
            SCOPED_TRACE(command + args);
            std::string err;
            EXPECT_NE(test::runCommand(std::string(CANOPY_RUNNER_PATH) + command + args, &err), 0) << err;
            EXPECT_NE(err.find(named), std::string::npos) << err;
            EXPECT_EQ(err.find("nan"), std::string::npos) << err;
            EXPECT_FALSE(std::filesystem::exists(png));
            EXPECT_FALSE(std::filesystem::exists(report));
        }
    }
    // --forest builds the embedded forest: a SCENE with it is refused too.
    const std::filesystem::path scene = test::writeInstancedForest(dir, "forest-scene", false, test::gridPlacements(1));
    std::string err;
    EXPECT_NE(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render " + scene.string() + " --forest 3 -o " + png, &err), 0);
    EXPECT_NE(err.find("--forest"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(png));
}
#endif
