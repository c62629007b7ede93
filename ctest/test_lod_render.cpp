// Level of detail through the sample renderer and the runner (issue 17; docs/lod.md, "The
// renderer"): the embedded forest with LOD on against the same forest at full detail, and
// `canopy render --lod on|off` end to end.
//  * LOD on with every instance at full detail (a threshold no leaf falls below) is the full-detail
//    picture: the reordered triangles, the leaf-centre stream and the per-frame instance records
//    change nothing but the order of the light map's sums;
//  * LOD on at the default thresholds, the forest seen from outside: most leaves are dropped, and
//    the kept, grown leaves cover the crowns as all the leaves do (foliage pixels), with the same
//    light (the mean V the shading applies on foliage and on the ground) and the same mean colour;
//  * a scene without instance sets (the single tree) is drawn as without LOD, bit for bit;
//  * the runner: --lod on/off in the features JSON with the settings, bad values refused by name
//    with nothing written.
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "render_frame.h"
#include "json_text.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;

namespace {

render::RenderSettings forestView() {
    // From the forest's corner, across it: trees from 10 m to 70 m, at every level.
    render::RenderSettings s = test::directForestView(240, 135, glm::vec3(-30.f, 5.f, -30.f), glm::vec3(0.f, 3.f, 0.f));
    s.aovs = true;
    return s;
}

// The same view with LOD on, at the default thresholds.
render::RenderSettings lodView() {
    render::RenderSettings s = forestView();
    s.lod = true;
    return s;
}

// Leaves at full detail: every instance set's leaves times its instances.
uint64_t fullDetailLeaves(const scene::Scene& scene) {
    uint64_t sum = 0;
    for (const scene::Leaf& leaf : scene.leaves) {
        const int set = scene.primitives[leaf.primitive].instanceSet;
        sum += set >= 0 ? scene.instanceSets[size_t(set)].transforms.size() : 0;
    }
    return sum;
}

scene::Scene forest() {
    scene::ProceduralForestParams params;
    params.treeCount = 64;
    params.tree.leafCount = 1000;
    return scene::makeProceduralForest(params);
}

using Frame = test::RenderedFrame;
Frame renderOrFail(const scene::Scene& scene, const render::RenderSettings& settings) { return test::renderFrameOrFail(scene, settings); }

// Per class (1 foliage, 3 receiver): pixels, their mean V, and the image's mean linear colour.
struct Summary {
    size_t pixels[4] = {0, 0, 0, 0};
    double meanV[4] = {0, 0, 0, 0};
    double meanColor[3] = {0, 0, 0};
};

Summary summarise(const render::RenderedImage& img) {
    Summary s;
    const render::AovImages& aov = img.aov;
    for (uint32_t y = 0; y < aov.height; ++y)
        for (uint32_t x = 0; x < aov.width; ++x) {
            const int c = int(std::lround(aov.surfaceClass(x, y)));
            if (c < 0 || c > 3) continue;
            s.pixels[c]++;
            s.meanV[c] += aov.v(x, y);
        }
    for (int c = 0; c < 4; ++c) s.meanV[c] /= std::max<size_t>(s.pixels[c], 1);
    const size_t n = size_t(img.width) * img.height;
    for (size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) s.meanColor[k] += img.rgba[4 * i + size_t(k)] / double(n);
    return s;
}

uint64_t lodNumber(const render::FeatureReport& report, const std::string& name) {
    for (const auto& [key, value] : report.lod)
        if (key == name) return std::stoull(value);
    ADD_FAILURE() << "no '" << name << "' in FeatureReport::lod";
    return 0;
}

double maxDifference(const render::RenderedImage& a, const render::RenderedImage& b) {
    if (a.rgba.size() != b.rgba.size() || a.rgba.empty()) return INFINITY;
    double worst = 0.0;
    for (size_t i = 0; i < a.rgba.size(); ++i) worst = std::max(worst, double(std::abs(a.rgba[i] - b.rgba[i])));
    return worst;
}

}  // namespace

TEST(LodRender, FullDetailThroughTheLodPathIsTheFullDetailPicture) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene trees = forest();
    const Frame off = renderOrFail(trees, forestView());
    render::RenderSettings s = lodView();
    s.lodSettings.fullDetailPixels = s.lodSettings.lowestDetailPixels = 1e-6f;  // no leaf projects below it
    const Frame on = renderOrFail(trees, s);
    ASSERT_TRUE(on.stats.features.find("level_of_detail")->enabled);
    EXPECT_EQ(lodNumber(on.stats.features, "shading_leaves"), lodNumber(on.stats.features, "full_detail_leaves"));
    EXPECT_EQ(lodNumber(on.stats.features, "full_detail_leaves"), fullDetailLeaves(trees));
    // The light map's additive sums run in another triangle order: rounding only.
    EXPECT_LT(maxDifference(off.image, on.image), 1e-4) << "LOD at full detail must draw the full-detail picture";
    const Summary a = summarise(off.image), b = summarise(on.image);
    EXPECT_EQ(a.pixels[1], b.pixels[1]);
}

TEST(LodRender, FarTreesDropLeavesAndKeepCoverageAndLight) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene trees = forest();
    const Frame off = renderOrFail(trees, forestView());
    render::RenderSettings s = lodView();
    const Frame on = renderOrFail(trees, s);
    const uint64_t full = lodNumber(on.stats.features, "full_detail_leaves");
    const uint64_t drawn = lodNumber(on.stats.features, "shading_leaves");
    EXPECT_LT(drawn * 3, full) << "across the forest most trees are far: most leaves are dropped";
    EXPECT_GT(drawn, 0u);
    const Summary a = summarise(off.image), b = summarise(on.image);
    std::printf("foliage px %zu -> %zu, ground px %zu -> %zu, V foliage %.4f -> %.4f, V ground %.4f -> %.4f, leaves %llu -> %llu\n",
                a.pixels[1], b.pixels[1], a.pixels[3], b.pixels[3], a.meanV[1], b.meanV[1], a.meanV[3], b.meanV[3],
                static_cast<unsigned long long>(full), static_cast<unsigned long long>(drawn));
    ASSERT_GT(a.pixels[1], 1000u);
    // Grown leaves keep the crowns' coverage (without growth, a quarter of the leaves covers far less).
    EXPECT_NEAR(double(b.pixels[1]) / double(a.pixels[1]), 1.0, 0.10);
    // The count weight keeps the light: the crowns' own shadowing and the shadows on the ground.
    EXPECT_NEAR(b.meanV[1], a.meanV[1], 0.05);
    EXPECT_NEAR(b.meanV[3], a.meanV[3], 0.05);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.meanColor[k], a.meanColor[k], 0.05 * a.meanColor[k] + 1e-3) << "channel " << k;
}

TEST(LodRender, SceneWithoutInstanceSetsIsDrawnAsWithoutLod) {
    CANOPY_REQUIRE_DEVICE();
    scene::ProceduralTreeParams params;
    params.leafCount = 500;
    const scene::Scene tree = scene::makeProceduralTree(params);
    render::RenderSettings s = forestView();
    s.cascades = 0;
    const Frame off = renderOrFail(tree, s);
    s.lod = true;
    const Frame on = renderOrFail(tree, s);
    EXPECT_FALSE(on.stats.features.find("level_of_detail")->enabled);
    EXPECT_NE(on.stats.features.find("level_of_detail")->reason.find("no tree asset"), std::string::npos);
    EXPECT_EQ(off.image.rgba, on.image.rgba);
}

TEST(LodRender, BadSettingsAreRefusedByTheRenderer) {
    CANOPY_REQUIRE_DEVICE();
    render::RenderSettings s = lodView();
    s.lodSettings.lowestDetailPixels = 8.f;  // above fullDetailPixels 4
    std::string error;
    EXPECT_FALSE(render::renderScene(*test::testHost(), forest(), s, nullptr, nullptr, &error));
    EXPECT_NE(error.find("inverted"), std::string::npos) << error;
    s.lodSettings.lowestDetailPixels = NAN;
    error.clear();
    EXPECT_FALSE(render::renderScene(*test::testHost(), forest(), s, nullptr, nullptr, &error));
    EXPECT_NE(error.find("lowestDetailPixels"), std::string::npos) << error;
}

#ifdef CANOPY_RUNNER_PATH
TEST(LodRunner, LodOnAndOffInTheFeaturesJson) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    int run = 0;
    for (const char* mode : {"on", "off", "on --lod-light full"}) {
        SCOPED_TRACE(mode);
        const std::string stem = "lod_" + std::to_string(run++);
        const std::filesystem::path png = dir / (stem + ".png"), json = dir / (stem + ".json");
        const std::string command = std::string(CANOPY_RUNNER_PATH) + " render --forest 16 --leaves 300 --width 96 --height 54 " +
                                    "--light-map-size 128 --terms direct --validation --lod " + mode +
                                    " --lod-full-px 6 --lod-lowest-px 1 -o " + png.string() + " --features-json " + json.string();
        std::string err;
        ASSERT_EQ(test::runCommand(command, &err), 0) << command << "\n" << err;
        EXPECT_TRUE(std::filesystem::exists(png));
        const std::string text = test::compactJson(test::readText(json));
        const bool on = std::string(mode) != "off", lightFull = std::string(mode).find("full") != std::string::npos;
        if (on) {
            EXPECT_NE(text.find(lightFull ? "\"light_level\":\"full detail\"" : "\"light_level\":\"the shading level\""),
                      std::string::npos)
                << text;
        }
        EXPECT_NE(text.find(std::string("\"level_of_detail\":{\"enabled\":") + (on ? "true" : "false")), std::string::npos) << text;
        EXPECT_NE(text.find(std::string("\"lod\":{\"enabled\":") + (on ? "true" : "false") +
                            ",\"full_detail_pixels\":6,\"lowest_detail_pixels\":1,\"levels_per_octave\":4"),
                  std::string::npos)
            << text;
        EXPECT_EQ(text.find("\"shading_leaves\""), on ? text.find("\"shading_leaves\"") : std::string::npos) << text;
        if (on) {
            EXPECT_NE(text.find("\"renderer.lod_leaf_centres\""), std::string::npos) << text;
        }
        // What the runner says was drawn (issue 25 item 3: it printed the full triangle count as drawn):
        // with LOD, the shading pass's leaves, fewer than at full detail and the JSON's shading_leaves.
        const size_t said = err.find("level of detail: the shading pass drew ");
        EXPECT_EQ(said != std::string::npos, on) << err;
        EXPECT_EQ(err.find("triangles at full detail)") != std::string::npos, on) << err;
        if (on && said != std::string::npos) {
            unsigned long long drew = 0, full = 0;
            ASSERT_EQ(std::sscanf(err.c_str() + said, "level of detail: the shading pass drew %llu of the %llu", &drew, &full), 2) << err;
            EXPECT_GT(drew, 0u);
            EXPECT_LT(drew, full) << err;
            EXPECT_NE(text.find("\"shading_leaves\":" + std::to_string(drew)), std::string::npos) << text;
            EXPECT_NE(text.find("\"full_detail_leaves\":" + std::to_string(full)), std::string::npos) << text;
        }
    }
}

TEST(LodRunner, BadValuesAreRefusedByName) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const struct {
        const char* args;
        const char* named;
    } cases[] = {{"--lod maybe", "--lod"},
                 {"--lod on --lod-full-px nan", "--lod-full-px"},
                 {"--lod on --lod-full-px 0", "--lod-full-px"},
                 {"--lod on --lod-full-px inf", "--lod-full-px"},
                 {"--lod on --lod-lowest-px -1", "--lod-lowest-px"},
                 {"--lod on --lod-lowest-px 8", "inverted"},
                 {"--lod on --lod-levels-per-octave 0", "--lod-levels-per-octave"},
                 {"--lod on --lod-light half", "--lod-light"}};
    for (const auto& c : cases) {
        SCOPED_TRACE(c.args);
        const std::filesystem::path png = dir / "refused.png";
        std::filesystem::remove(png);
        const std::string command = std::string(CANOPY_RUNNER_PATH) + " render --forest 4 --leaves 50 --width 32 --height 24 " +
                                    c.args + " -o " + png.string();
        std::string err;
        EXPECT_NE(test::runCommand(command, &err), 0) << command;
        EXPECT_NE(err.find(c.named), std::string::npos) << err;
        EXPECT_EQ(err.find("nan "), std::string::npos) << err;
        EXPECT_FALSE(std::filesystem::exists(png)) << "nothing is written when refused";
    }
}
#endif
