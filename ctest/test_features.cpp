// Issue 7, "leave out what a given scene does not need" (docs/features.md). Each rule: the feature
// is reported off, its pipelines and resources are absent (RenderStats::features, the same report
// `canopy render --features-json` writes, or the Canopy API), and where the feature could not have
// contributed the image equals the one rendered with every path forced on (forceAllPaths, the
// renderer as it was before the feature plan). Values are checked against analytic expectations
// (counts of a known quad, Lambert on the ground), never against the implementation alone.
#include <gtest/gtest.h>

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "gpu_helpers.h"
#include "json_text.h"
#include "leaf_fixtures.h"
#include "pass_fixtures.h"
#include "render_frame.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

render::RenderSettings smallCanopy() { return test::smallRender(96, 72, 128, 256); }

render::RenderedImage renderOrFail(const scene::Scene& scene, const render::RenderSettings& s, render::RenderStats* stats) {
    render::RenderedImage img;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, s, &img, stats, &error)) << error;
    return img;
}

// Largest per-channel difference of two linear images (inf when the sizes differ).
float maxDifference(const render::RenderedImage& a, const render::RenderedImage& b) {
    if (a.rgba.size() != b.rgba.size() || a.rgba.empty()) return INFINITY;
    float worst = 0.f;
    for (size_t i = 0; i < a.rgba.size(); ++i) worst = std::max(worst, std::abs(a.rgba[i] - b.rgba[i]));
    return worst;
}

size_t coveredPixels(const render::RenderedImage& img) {
    size_t n = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) n += img.rgba[i] > 0.5f;
    return n;
}

bool hasResourceContaining(const render::FeatureReport& r, const std::string& text) {
    for (const render::ResourceUse& u : r.resources)
        if (u.name.find(text) != std::string::npos) return true;
    return false;
}

// The hand-made tree without its trunk and ground: foliage only, nothing receives.
scene::Scene foliageOnlyTree(uint32_t leaves) {
    scene::Scene s = test::makeTestTree(leaves, 7, /*ground*/ false);
    s.primitives.erase(s.primitives.begin());  // the trunk (an occluder, a receiver in Canopy's sense)
    for (scene::Leaf& l : s.leaves) l.primitive = 0;
    return s;
}

scene::Scene withLeafTransparency(scene::Scene s, float alpha) {
    for (scene::Leaf& l : s.leaves) l.transparency = alpha;
    for (scene::Material& m : s.materials) m.transparency = alpha;
    return s;
}

}  // namespace

// ---- receivers ----
TEST(Features, NoReceiversNoReceiverPipeline) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = foliageOnlyTree(150);
    render::RenderStats stats;
    const render::RenderedImage img = renderOrFail(scene, smallCanopy(), &stats);
    const render::FeatureReport& f = stats.features;
    ASSERT_TRUE(f.find("receiver_shadows"));
    EXPECT_FALSE(f.find("receiver_shadows")->enabled) << f.find("receiver_shadows")->reason;
    EXPECT_TRUE(f.hasPipeline("renderer.main.leaves"));
    EXPECT_FALSE(f.hasPipeline("renderer.main.receivers"));
    EXPECT_FALSE(f.hasPipeline("renderer.main"));
    EXPECT_EQ(render::featuresJson(f).find("receivers\""), std::string::npos);
    // No foliage over receivers: the physical leaf's ground and sky terms are compiled out.
    for (const char* term : {"crown_transmission", "sky_occlusion"}) {
        ASSERT_TRUE(f.find(term)) << term;
        EXPECT_FALSE(f.find(term)->enabled) << term << ": " << f.find(term)->reason;
    }
    EXPECT_NE(test::compactJson(render::featuresJson(f)).find("\"crown_scatter\":1,\"crown_transmission\":0,\"sky_occlusion\":0,\"crown_neighbours\":"), std::string::npos);
    EXPECT_NE(test::compactJson(render::featuresJson(f)).find("\"self_maps\":0,\"vertex_colors\":0}"), std::string::npos);
    // The receiver path could not have contributed: same pixels as the all-paths pipeline.
    render::RenderSettings all = smallCanopy();
    all.forceAllPaths = true;
    render::RenderStats allStats;
    const render::RenderedImage reference = renderOrFail(scene, all, &allStats);
    EXPECT_TRUE(allStats.features.hasPipeline("renderer.main"));
    EXPECT_GT(coveredPixels(img), 200u);
    EXPECT_LE(maxDifference(img, reference), 1e-6f);
}

TEST(Features, ReceiversGetTheirOwnPipeline) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = test::makeTestTree(150, 7, true);
    render::RenderStats stats;
    const render::RenderedImage img = renderOrFail(scene, smallCanopy(), &stats);
    EXPECT_TRUE(stats.features.find("receiver_shadows")->enabled);
    EXPECT_TRUE(stats.features.hasPipeline("renderer.main.leaves"));
    EXPECT_TRUE(stats.features.hasPipeline("renderer.main.receivers"));
    // The default leaf is the physical one, with every scattered-light term (foliage over receivers).
    for (const char* term : {"physical_leaf", "crown_scatter", "crown_transmission", "sky_occlusion"})
        EXPECT_TRUE(stats.features.find(term) && stats.features.find(term)->enabled) << term;
    render::RenderSettings all = smallCanopy();
    all.forceAllPaths = true;
    const render::RenderedImage reference = renderOrFail(scene, all, nullptr);
    EXPECT_LE(maxDifference(img, reference), 1e-6f);  // split pipelines, same shading
}

// ---- opaque leaves: no back-side term, no count weighting ----
TEST(Features, OpaqueLeavesDropTheCountWeighting) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene opaque = withLeafTransparency(test::makeTestTree(150, 3, true), 0.f);
    render::RenderSettings s = smallCanopy();
    s.captureLightMap = true;
    render::RenderStats stats;
    const render::RenderedImage img = renderOrFail(opaque, s, &stats);
    ASSERT_TRUE(stats.features.find("back_side_term"));
    EXPECT_FALSE(stats.features.find("back_side_term")->enabled);
    const std::string json = test::compactJson(render::featuresJson(stats.features));
    EXPECT_NE(json.find("\"canopy.light_pass\",\"spec_constants\":{\"use_alpha_mask\":1,\"count_weighting\":0,\"wind\":0}"),
              std::string::npos) << json;
    // Opaque laminas (t = 0): the transmitted terms are compiled out, the ground term with them.
    EXPECT_NE(json.find("\"leaf_model\":1,\"leaf_transmission\":0,\"crown_scatter\":1,\"crown_transmission\":0"),
              std::string::npos) << json;
    EXPECT_FALSE(stats.features.find("crown_transmission")->enabled);

    // Forced on: a weight of 1 - 0 per leaf, so light map and image are identical.
    s.forceAllPaths = true;
    render::RenderStats forcedStats;
    const render::RenderedImage forced = renderOrFail(opaque, s, &forcedStats);
    EXPECT_TRUE(forcedStats.features.find("back_side_term")->enabled);
    ASSERT_EQ(img.lightMap.rgba.size(), forced.lightMap.rgba.size());
    EXPECT_TRUE(img.lightMap.rgba == forced.lightMap.rgba);
    EXPECT_LE(maxDifference(img, forced), 1e-6f);
    // The counts are whole numbers (unweighted) and some texel sees several leaves.
    float maxCount = 0.f;
    for (size_t i = 2; i < img.lightMap.rgba.size(); i += 4) {
        EXPECT_EQ(img.lightMap.rgba[i], std::round(img.lightMap.rgba[i]));
        maxCount = std::max(maxCount, img.lightMap.rgba[i]);
    }
    EXPECT_GE(maxCount, 2.f);
}

// ---- wind (docs/wind.md): off unless asked; on, strength 0 is the image without wind, bit for bit ----
TEST(Features, WindIsCompiledInOnlyWhenAsked) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = test::makeTestTree(150, 5, true);
    render::RenderStats still;
    const render::RenderedImage rest = renderOrFail(scene, smallCanopy(), &still);
    ASSERT_TRUE(still.features.find("wind"));
    EXPECT_FALSE(still.features.find("wind")->enabled);
    EXPECT_NE(test::compactJson(render::featuresJson(still.features)).find("\"aovs\":0,\"cascades\":1,\"wind\":0,\"normal_maps\":0,\"light_count\":1,\"spot_lights\":0,\"point_lights\":0,\"light_filter\":0,\"stencil_counts\":1,\"temporal_v\":0,\"leaf_model\":1"), std::string::npos);
    render::RenderSettings s = smallCanopy();
    s.wind = true;
    render::RenderStats calmStats;
    const render::RenderedImage calm = renderOrFail(scene, s, &calmStats);  // windDesc: strength 0
    EXPECT_TRUE(calmStats.features.find("wind")->enabled);
    const std::string json = test::compactJson(render::featuresJson(calmStats.features));
    // The physical leaf counts whole leaves: no count weighting.
    EXPECT_NE(json.find("\"count_weighting\":0,\"wind\":1}"), std::string::npos) << json;
    EXPECT_NE(json.find("\"aovs\":0,\"cascades\":1,\"wind\":1,\"normal_maps\":0,\"light_count\":1"), std::string::npos) << json;
    EXPECT_EQ(maxDifference(rest, calm), 0.f) << "strength 0 must be the rest pose, bit for bit";
    s.windDesc.strength = 2.f;
    s.windDesc.time = 1.3;
    const render::RenderedImage windy = renderOrFail(scene, s, nullptr);
    EXPECT_GT(maxDifference(rest, windy), 0.05f) << "the wind moves the tree";
}

TEST(Features, TranslucentLeavesKeepTheCountWeighting) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = withLeafTransparency(test::makeTestTree(60, 3, true), 0.25f);
    render::RenderStats stats;
    // The paper's leaf passes alpha straight: the count is opacity-weighted.
    render::RenderSettings paper = smallCanopy();
    paper.leafModel = render::LeafModel::Paper;
    renderOrFail(scene, paper, &stats);
    EXPECT_TRUE(stats.features.find("back_side_term")->enabled);
    // The physical leaf passes nothing straight: whole leaves, no weighting.
    render::RenderStats physical;
    renderOrFail(scene, smallCanopy(), &physical);
    EXPECT_FALSE(physical.features.find("back_side_term")->enabled);
}

// The API level: one opaque quad across the light; its texels count exactly 1, weighted or not,
// and 1 - alpha when translucent (the weighted variant is chosen by itself).
TEST(Features, LightPassVariantFollowsTheLeaves) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    for (float alpha : {0.f, 0.25f})
        for (bool force : {false, true}) {
            SCOPED_TRACE("alpha " + std::to_string(alpha) + (force ? " forced" : ""));
            test::LeafMesh mesh;
            mesh.leafCount = 1;
            mesh.transparency = {alpha};
            mesh.quad({-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, 1);
            const LightPassDesc desc{.geometry = mesh.desc(), .width = 16, .height = 16, .forceCountWeighting = force};
            test::SingleTreePassPtr pass = test::makeLightPass(context.get(), desc);
            ASSERT_TRUE(pass);
            EXPECT_EQ(lightPassFeatures(pass.get()).countWeighting, force || alpha > 0.f);
            EXPECT_FALSE(lightPassFeatures(pass.get()).alphaMasks);
            ASSERT_EQ(setLight(pass.get(), DirectionalLight{{0.f, -1.f, 0.f}}), Result::Success);
            ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
            ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { recordLightPass(pass.get(), cmd, consumer); }),
                      VK_SUCCESS);
            const std::vector<float> texels = test::readLightMap(*test::testHost(), lightMapInfo(pass.get()));
            const float centre = texels[(8 * 16 + 8) * 4 + 3];
            EXPECT_EQ(centre, 1.f - alpha);
        }
}

// ---- baked ambient ----
TEST(Features, NoBakedAmbientNoAmbientAttributes) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = test::makeTestTree(120, 5, true);
    ASSERT_FALSE(scene.hasBakedAmbient());
    render::RenderStats stats;
    renderOrFail(scene, smallCanopy(), &stats);
    EXPECT_FALSE(stats.features.find("baked_ambient")->enabled);
    EXPECT_TRUE(hasResourceContaining(stats.features, "renderer.vertices (32 B)"));
    size_t vertices = 0;
    for (const scene::Primitive& p : scene.primitives) vertices += p.positions.size();
    for (const render::ResourceUse& r : stats.features.resources)
        if (r.name.rfind("renderer.vertices", 0) == 0) {
            EXPECT_GE(r.bytes, vertices * 32u);
        }
    EXPECT_NE(test::compactJson(render::featuresJson(stats.features)).find("\"baked_ambient\":0"), std::string::npos);

    render::SceneBakeSettings bake;
    bake.resolution = 32;
    bake.maskSize = 16;
    std::string error;
    ASSERT_TRUE(render::bakeSceneInPlace(*test::testHost(), scene, bake, nullptr, &error)) << error;
    ASSERT_TRUE(scene.hasBakedAmbient());
    render::RenderStats bakedStats;
    renderOrFail(scene, smallCanopy(), &bakedStats);
    EXPECT_TRUE(bakedStats.features.find("baked_ambient")->enabled);
    EXPECT_TRUE(hasResourceContaining(bakedStats.features, "renderer.vertices (56 B"));
    EXPECT_NE(test::compactJson(render::featuresJson(bakedStats.features)).find("\"baked_ambient\":1"), std::string::npos);
}

// ---- constant ambient: no environment resources ----
TEST(Features, ConstantAmbientNoEnvironmentMap) {
    CANOPY_REQUIRE_DEVICE();
    render::RenderStats stats;
    renderOrFail(test::makeTestTree(60, 5, true), smallCanopy(), &stats);
    EXPECT_FALSE(stats.features.find("environment_map")->enabled);
    EXPECT_FALSE(hasResourceContaining(stats.features, "env"));
}

// ---- no foliage: no Canopy at all ----
TEST(Features, NoFoliageNoCanopyObjects) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = test::makeTestTree(10, 5, true);
    scene.primitives.erase(scene.primitives.begin() + 1);  // the leaves
    scene.leaves.clear();
    ASSERT_FALSE(scene.hasFoliage());
    render::RenderSettings s = smallCanopy();
    s.lightDirection = glm::vec3(0, -1, 0);
    s.cameraPosition = glm::vec3(0, 6, 0.01f);
    s.cameraTarget = glm::vec3(0, 0, 0);
    render::RenderStats stats;
    const render::RenderedImage img = renderOrFail(scene, s, &stats);
    EXPECT_FALSE(stats.features.canopyContext);
    EXPECT_FALSE(stats.features.find("self_shadowing")->enabled);
    EXPECT_FALSE(hasResourceContaining(stats.features, "canopy."));
    EXPECT_FALSE(stats.features.hasPipeline("canopy.light_pass"));
    EXPECT_FALSE(stats.features.hasPipeline("renderer.main.leaves"));
    // Ground lit normally: albedo * (ambient + light) under a vertical light, beside the trunk.
    const glm::vec3 albedo(0.35f, 0.33f, 0.25f);
    const glm::vec3 expected = albedo * (s.ambientColor + s.lightColor);
    const float* p = &img.rgba[(size_t(10) * img.width + 10) * 4];
    EXPECT_NEAR(p[0], expected.r, 2e-3f);
    EXPECT_NEAR(p[1], expected.g, 2e-3f);
    EXPECT_NEAR(p[2], expected.b, 2e-3f);
}

// ---- ambient-only frames need no light map ----
TEST(Features, AmbientOnlyNeedsNoLightPass) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = test::makeTestTree(80, 5, true);
    render::RenderSettings s = smallCanopy();
    s.terms = render::Terms::Ambient;
    render::RenderStats stats;
    const render::RenderedImage img = renderOrFail(scene, s, &stats);
    EXPECT_FALSE(stats.features.canopyContext);
    EXPECT_FALSE(stats.features.hasPipeline("canopy.light_pass"));
    s.forceAllPaths = true;
    EXPECT_LE(maxDifference(img, renderOrFail(scene, s, nullptr)), 1e-6f);
}

// ---- static light and foliage: the light map is recorded once ----
TEST(Features, StaticLightMapIsRasterisedOnce) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_TRUE(context);
    test::LeafMesh mesh;
    mesh.leafCount = 2;
    mesh.transparency = {0.f, 0.5f};
    for (uint32_t leaf = 1; leaf <= 2; ++leaf) {
        const float y = float(leaf);
        mesh.quad({-1, y, -1}, {1, y, -1}, {1, y, 1}, {-1, y, 1}, leaf);
    }
    LightPassDesc desc{.geometry = mesh.desc(), .width = 16, .height = 16, .reuseUnchangedMap = true};
    test::SingleTreePassPtr pass = test::makeLightPass(context.get(), desc);
    ASSERT_TRUE(pass);
    desc.reuseUnchangedMap = false;  // the default: every record rasterises
    test::SingleTreePassPtr eager = test::makeLightPass(context.get(), desc);
    ASSERT_TRUE(eager);
    host::VulkanHost& h = *test::testHost();
    const ImageState shader{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                            VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    const ImageState transfer{VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT};
    auto record = [&](const ImageState& consumer) {
        Result r = Result::VulkanError;
        EXPECT_EQ(h.submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass.get(), cmd, consumer); }), VK_SUCCESS);
        EXPECT_EQ(r, Result::Success);
    };
    ASSERT_EQ(setLight(pass.get(), DirectionalLight{{0.f, -1.f, 0.f}}), Result::Success);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 0u);
    record(shader);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 1u);
    const std::vector<float> first = test::readLightMap(h, lightMapInfo(pass.get()));
    // Two leaves above each other, opacities 1 and 0.5: the centre counts 1.5.
    EXPECT_EQ(first[(8 * 16 + 8) * 4 + 3], 1.5f);

    record(shader);                        // nothing changed: no raster
    record(transfer);                      // only the layout moves (contents kept)
    ASSERT_EQ(setLight(pass.get(), DirectionalLight{{0.f, -2.f, 0.f}}), Result::Success);  // same direction
    record(shader);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 1u);
    EXPECT_EQ(lightMapInfo(pass.get()).layout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    EXPECT_TRUE(test::readLightMap(h, lightMapInfo(pass.get())) == first);

    invalidateLightMap(pass.get());        // the host moved the foliage
    record(shader);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 2u);
    EXPECT_TRUE(test::readLightMap(h, lightMapInfo(pass.get())) == first);  // re-cleared, not accumulated
    ASSERT_EQ(setLight(pass.get(), DirectionalLight{{0.3f, -1.f, 0.f}}), Result::Success);
    record(shader);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 3u);
    ASSERT_EQ(resizeLightMap(pass.get(), 24, 24), Result::Success);
    record(shader);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 4u);

    ASSERT_EQ(setLight(eager.get(), DirectionalLight{{0.f, -1.f, 0.f}}), Result::Success);
    for (int i = 0; i < 3; ++i) {
        Result r = Result::VulkanError;
        ASSERT_EQ(h.submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(eager.get(), cmd, shader); }), VK_SUCCESS);
        EXPECT_EQ(r, Result::Success);
    }
    EXPECT_EQ(lightPassRasterCount(eager.get()), 3u);
    EXPECT_TRUE(test::readLightMap(h, lightMapInfo(eager.get())) == first);
}

TEST(Features, RendererReusesTheLightMapAcrossTimedFrames) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = test::makeTestTree(80, 5, true);
    render::RenderSettings s = smallCanopy();
    s.timedFrames = 3;
    render::RenderStats moving;
    const render::RenderedImage a = renderOrFail(scene, s, &moving);
    EXPECT_EQ(moving.features.lightPassRasters, 4u);
    EXPECT_FALSE(moving.features.find("light_map_reuse")->enabled);
    s.reuseLightMap = true;
    render::RenderStats still;
    const render::RenderedImage b = renderOrFail(scene, s, &still);
    EXPECT_EQ(still.features.lightPassRasters, 1u);
    EXPECT_TRUE(still.features.find("light_map_reuse")->enabled);
    EXPECT_LE(maxDifference(a, b), 0.f);
}

#ifdef CANOPY_RUNNER_PATH
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

// The runner's --features-json: valid JSON, every required feature named with a reason, resources
// with byte counts, pipelines with their specialization constants.
TEST(Features, RunnerWritesTheFeaturesJson) {
    CANOPY_REQUIRE_DEVICE();
    // Per test variant (with -DCANOPY_TEST_SPLIT_SYNC=ON plain and .sync run in parallel and must not share the files).
    const std::string dir = test::env("CANOPY_TEST_OUTPUT_DIR", CANOPY_FEATURES_TEST_OUTPUT) + "/features";
    std::filesystem::create_directories(dir);
    const std::string json = dir + "/features.json", png = dir + "/features.png";
    std::filesystem::remove(json);
    const std::string command = std::string(CANOPY_RUNNER_PATH) + " render -o " + png +
                                " --width 64 --height 48 --leaves 300 --light-map-size 128 --bake-resolution 32"
                                " --light-map-encoding rgba32f --validation --features-json " + json + " 2> " + dir + "/stderr.txt";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream in(json);
    ASSERT_TRUE(in) << json;
    const nlohmann::json doc = nlohmann::json::parse(in, nullptr, /*allow_exceptions*/ false);
    ASSERT_FALSE(doc.is_discarded()) << "not valid JSON: " << json;
    for (const char* name : {"receiver_shadows", "back_side_term", "environment_map", "baked_ambient", "self_shadowing",
                             "light_map_reuse"}) {
        SCOPED_TRACE(name);
        ASSERT_TRUE(doc["features"].contains(name));
        EXPECT_TRUE(doc["features"][name]["enabled"].is_boolean());
        EXPECT_FALSE(doc["features"][name]["reason"].get<std::string>().empty());
    }
    // The embedded tree: translucent leaves on a ground, baked at render time, constant ambient; the
    // physical leaf (the default) counts whole leaves in the map and has every scattered-light term
    // (crown_neighbours from the render-time bake's leaf-to-leaf light).
    EXPECT_TRUE(doc["features"]["receiver_shadows"]["enabled"].get<bool>());
    EXPECT_FALSE(doc["features"]["back_side_term"]["enabled"].get<bool>());
    for (const char* term : {"physical_leaf", "crown_scatter", "crown_transmission", "sky_occlusion", "crown_neighbours"})
        EXPECT_TRUE(doc["features"][term]["enabled"].get<bool>()) << term;
    EXPECT_TRUE(doc["features"]["baked_ambient"]["enabled"].get<bool>());
    EXPECT_FALSE(doc["features"]["environment_map"]["enabled"].get<bool>());
    bool lightMap = false;
    uint64_t sum = 0;
    for (const auto& r : doc["resources"]) {
        sum += r["bytes"].get<uint64_t>();
        // 128^2 RGBA32F (the encoding pinned above): at least 256 KiB of device memory.
        if (r["name"] == "canopy.light_pass.light_map") lightMap = r["bytes"].get<uint64_t>() >= 128u * 128u * 16u;
    }
    EXPECT_TRUE(lightMap);
    EXPECT_EQ(sum, doc["total_bytes"].get<uint64_t>());
    bool lightPassPipeline = false;
    for (const auto& p : doc["pipelines"])
        if (p["name"] == "canopy.light_pass") lightPassPipeline = p["spec_constants"]["count_weighting"] == 0;
    EXPECT_TRUE(lightPassPipeline);
    // The map-initialising draw is listed exactly where Canopy creates it: on a CPU device (LightMapInit::Auto).
    bool initPipeline = false;
    for (const auto& p : doc["pipelines"]) initPipeline = initPipeline || p["name"] == "canopy.light_map_init";
    EXPECT_EQ(initPipeline, test::testHost()->properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
}
#endif
