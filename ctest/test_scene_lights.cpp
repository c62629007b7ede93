// Several lights in the sample renderer (issue 15 item 2): a light pass and map per light, shading
// summing them, spot and point code only in pipelines whose scene has such a light (features JSON),
// the runner's repeatable --light (AOV V0, V1, ... and AOV.json listing each light, every light's V
// against the exact ray cast by canopy_aov_error), and bad --light values refused by name with
// nothing written.
#include <gtest/gtest.h>

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "json_text.h"
#include "render_frame.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

render::RenderSettings small() { return test::smallRender(96, 72, 128, 256); }

render::SceneLight spotLight(glm::vec3 position, glm::vec3 direction, float halfAngle) {
    render::SceneLight l;
    l.kind = canopy::LightType::Spot;
    l.position = position;
    l.direction = direction;
    l.halfAngleDegrees = halfAngle;
    return l;
}

render::SceneLight pointLight(glm::vec3 position) {
    render::SceneLight l;
    l.kind = canopy::LightType::Point;
    l.position = position;
    return l;
}

double meanColour(const render::RenderedImage& img) {
    double sum = 0.0;
    for (size_t i = 0; i < img.rgba.size(); i += 4) sum += img.rgba[i] + img.rgba[i + 1] + img.rgba[i + 2];
    return sum / double(img.rgba.size() / 4);
}

}  // namespace

// A sun alone: no spot or point pass and no spot or point code in the main pipelines; a spot and a
// point light: their passes (one perspective layer, six faces) and the pipelines' constants on.
TEST(SceneLights, FeaturesNameTheLightTypesPresent) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(200, 3, true);
    render::RenderSettings s = small();
    render::RenderStats sunStats;
    render::RenderedImage img;
    std::string error;
    ASSERT_TRUE(render::renderScene(*test::testHost(), tree, s, &img, &sunStats, &error)) << error;
    const std::string sun = test::compactJson(render::featuresJson(sunStats.features));
    EXPECT_FALSE(sunStats.features.find("spot_lights")->enabled);
    EXPECT_FALSE(sunStats.features.find("point_lights")->enabled);
    EXPECT_NE(sun.find("\"light_count\":1,\"spot_lights\":0,\"point_lights\":0,\"light_filter\":0,\"stencil_counts\":1,\"temporal_v\":0,\"leaf_model\":1"), std::string::npos) << sun;
    EXPECT_EQ(sun.find("canopy.light_pass_1"), std::string::npos) << sun;

    s.lights = {render::SceneLight{}, spotLight({-2.f, 0.5f, 0.f}, {0.7f, 1.f, 0.f}, 35.f), pointLight({0.5f, 2.5f, 0.3f})};
    render::RenderStats stats;
    ASSERT_TRUE(render::renderScene(*test::testHost(), tree, s, &img, &stats, &error)) << error;
    const std::string json = test::compactJson(render::featuresJson(stats.features));
    EXPECT_TRUE(stats.features.find("spot_lights")->enabled);
    EXPECT_TRUE(stats.features.find("point_lights")->enabled);
    // The physical leaf (the default) counts whole leaves: no count weighting in any light's pass.
    EXPECT_NE(json.find("\"light_count\":3,\"spot_lights\":1,\"point_lights\":1,\"light_filter\":0,\"stencil_counts\":1,\"temporal_v\":0,\"leaf_model\":1"), std::string::npos) << json;
    EXPECT_NE(json.find("\"canopy.light_pass_1\",\"spec_constants\":{\"use_alpha_mask\":1,\"count_weighting\":0,\"wind\":0,\"light_type\":1}"),
              std::string::npos)
        << json;
    EXPECT_NE(json.find("\"light_type\":2}"), std::string::npos) << json;
    EXPECT_NE(json.find("canopy.light_pass_2.light_map"), std::string::npos) << json;
}

// Shading sums the lights: the direct-only picture of sun + spot is the sum of the two alone (the
// ambient term off; each light's map and shading are independent), to float rounding.
TEST(SceneLights, DirectLightOfTwoLightsIsTheSumOfEach) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(200, 3, true);
    render::RenderSettings s = small();
    s.terms = render::Terms::Direct;
    const render::SceneLight sun{}, spot = spotLight({-2.f, 0.5f, 0.f}, {0.7f, 1.f, 0.f}, 35.f);
    auto render = [&](std::vector<render::SceneLight> lights) {
        render::RenderSettings t = s;
        t.lights = lights;
        render::RenderedImage img;
        std::string error;
        EXPECT_TRUE(render::renderScene(*test::testHost(), tree, t, &img, nullptr, &error)) << error;
        return img;
    };
    const render::RenderedImage both = render({sun, spot}), a = render({sun}), b = render({spot});
    ASSERT_EQ(both.rgba.size(), a.rgba.size());
    ASSERT_EQ(both.rgba.size(), b.rgba.size());
    float worst = 0.f;
    for (size_t i = 0; i < both.rgba.size(); ++i)
        if (i % 4 != 3 && both.rgba[i / 4 * 4 + 3] > 0.5f)  // covered pixels (the sky is the background colour)
            worst = std::max(worst, std::abs(both.rgba[i] - (a.rgba[i] + b.rgba[i])));
    EXPECT_LE(worst, 1e-4f);
    EXPECT_GT(meanColour(b), 0.005) << "the spot lights something";
}

#ifdef CANOPY_RUNNER_PATH
namespace {

std::string runner() { return std::string(CANOPY_RUNNER_PATH); }

}  // namespace

// Three lights through the runner: AOV.json lists each with its channel; canopy_aov_error casts
// every light's exact rays and the foliage V of each is close to them.
TEST(SceneLightsRunner, EveryLightHasItsAovAgainstTheRayCast) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "lights.png").string(), exr = (dir / "lights.exr").string();
    const std::string lights =
        " --light directional:-0.45,-1,-0.35:0.4,0.4,0.4 --light spot:-3,1,2:0.6,0.5,-0.4:30:1,0.6,0.3 --light point:1.5,3.5,1.5";
    std::string err;
    // --leaf-model paper: canopy_aov_error's ray cast passes the leaf transparency alpha straight, as the
    // paper's leaf does (the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    ASSERT_EQ(test::runCommand(runner() + " render -o " + png + " --aov " + exr + " --width 160 --height 120 --leaves 1500" + lights +
                                   " --leaf-model paper --validation",
                               &err),
              0)
        << err;
    const std::string json = test::readText(dir / "lights.json");
    const auto doc = nlohmann::ordered_json::parse(json, nullptr, /*allow_exceptions*/ false);
    ASSERT_TRUE(doc.is_object() && doc["lights"].size() == 3u) << json;
    // Each light's keys in the order the runner writes them: type, where it is, its cone, its channel.
    auto keysOf = [](const nlohmann::ordered_json& light) {
        std::string keys;
        for (const auto& item : light.items()) keys += item.key() + " ";
        return keys;
    };
    const auto& lightsJson = doc["lights"];
    EXPECT_EQ(lightsJson[0]["type"], "directional");
    EXPECT_EQ(keysOf(lightsJson[0]).rfind("type direction ", 0), 0u) << json;
    EXPECT_EQ(lightsJson[0]["channel"], "V0");
    EXPECT_EQ(keysOf(lightsJson[1]).rfind("type direction position half_angle_degrees ", 0), 0u) << json;
    EXPECT_EQ(lightsJson[1]["type"], "spot");
    EXPECT_EQ(lightsJson[1]["position"], nlohmann::ordered_json({-3, 1, 2})) << json;
    EXPECT_EQ(lightsJson[1]["half_angle_degrees"], 30) << json;
    EXPECT_EQ(lightsJson[1]["channel"], "V1");
    EXPECT_EQ(keysOf(lightsJson[2]).rfind("type position ", 0), 0u) << json;
    EXPECT_EQ(lightsJson[2]["type"], "point");
    EXPECT_EQ(lightsJson[2]["position"], nlohmann::ordered_json({1.5, 3.5, 1.5})) << json;
    EXPECT_EQ(lightsJson[2]["channel"], "V2");
#ifdef CANOPY_AOV_ERROR_PATH
    std::string out;
    const std::string command = std::string(CANOPY_AOV_ERROR_PATH) + " " + exr + " --leaves 1500 > " + (dir / "aov_error.txt").string();
    ASSERT_EQ(test::runCommand(command, &err), 0) << err;
    out = test::readText(dir / "aov_error.txt");
    const std::regex line("aov_error light=([0-9]) type=([a-z]+) class=foliage pixels=([0-9]+) mae=([0-9.]+)");
    uint32_t seen = 0;
    for (std::sregex_iterator it(out.begin(), out.end(), line), end; it != end; ++it, ++seen) {
        const std::smatch& m = *it;
        EXPECT_GT(std::stoi(m[3]), 1000) << m[0];
        // Measured 0.023 (directional), 0.047 (spot), 0.022 (point) at this size (1024^2 maps, stepped model).
        EXPECT_LT(std::stod(m[4]), 0.08) << m[0];
    }
    EXPECT_EQ(seen, 3u) << out;
#endif
}

// Bad --light values: refused by name (the value and what is wrong), exit code non-zero, no image,
// no AOV file.
TEST(SceneLightsRunner, BadLightValuesAreRefusedByNameWithNothingWritten) {
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "bad.png").string(), exr = (dir / "bad.exr").string();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--light torch:0,1,0", "unknown light type 'torch'"},
        {"--light spot:0,1,0:0,1,0:0", "half angle 0"},
        {"--light spot:0,1,0:0,1,0:85", "for a wider cone use a point light"},
        {"--light spot:0,1,0:0,1,0", "missing HALF_ANGLE_DEGREES"},
        {"--light point:1,2", "POS '1,2' is not three finite numbers"},
        {"--light point:nan,1,0", "POS 'nan,1,0'"},
        {"--light directional:0,0,0", "the direction must be a finite, non-zero vector"},
        {"--light point:0,1,0:1,1,-1", "the colour must be finite and non-negative"},
        {"--light point:0,1,0:1,1,1:2", "unexpected '2'"},
        {"--light directional:0,-1,0 --light-dir 0,-1,0", "give one or the other"},
        {"--lighting baseline --light spot:0,1,0:0,1,0:30", "need --lighting canopy"},
    };
    for (const auto& [options, needle] : cases) {
        std::string err;
        EXPECT_NE(test::runCommand(runner() + " render -o " + png + " --aov " + exr + " --width 8 --height 8 " + options, &err), 0)
            << options;
        EXPECT_NE(err.find("--light"), std::string::npos) << options << ": " << err;
        EXPECT_NE(err.find(needle), std::string::npos) << options << ": " << err;
        EXPECT_FALSE(std::filesystem::exists(png)) << options;
        EXPECT_FALSE(std::filesystem::exists(exr)) << options;
    }
    std::string nine;
    for (int k = 0; k < 9; ++k) nine += " --light point:0," + std::to_string(k) + ",0";
    std::string err;
    EXPECT_NE(test::runCommand(runner() + " render -o " + png + " --width 8 --height 8" + nine, &err), 0);
    EXPECT_NE(err.find("at most 8"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(png));
}

// --shadow-distance (how far the cascades reach): a negative or non-finite distance is refused by
// name, exit code non-zero, no image.
TEST(SceneLightsRunner, BadShadowDistanceIsRefusedByNameWithNothingWritten) {
    const std::string png = (test::processTempDir() / "bad-distance.png").string();
    for (const char* value : {"-1", "nan", "inf"}) {
        std::string err;
        EXPECT_NE(test::runCommand(runner() + " render -o " + png + " --width 8 --height 8 --shadow-distance " + value, &err), 0) << value;
        EXPECT_NE(err.find("--shadow-distance must be a finite distance >= 0"), std::string::npos) << value << ": " << err;
        EXPECT_FALSE(std::filesystem::exists(png)) << value;
    }
}
#endif
