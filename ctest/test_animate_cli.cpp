// `canopy animate`'s sequence options (issue 25, item 3), through the `canopy` executable, each
// checked against what it must change so that ignoring it fails:
//   * --light-turn D: frame f's V0 is `canopy render --light-dir` of the start direction turned about
//     +Y by f * D (computed here with glm), pixel for pixel, and differs from frame 0's;
//   * --camera-orbit D: frame f's AOV positions are those `canopy render --camera-pos` gives from the
//     start position turned about the vertical through the target by f * D;
//   * --temporal: stderr says temporal V is on, and the frames after the first differ from the run
//     without it (frame 0, with no history, is the same);
//   * --light-lookup smooth: V0 differs from nearest's;
//   * --aov: one readable EXR per frame with P, class and V0, a .json beside it, and the flicker line;
//   * bad values refused by name, the output folder never made.
// Every run is under validation (and synchronization validation when CANOPY_SYNC_VALIDATION=1, as ctest sets it).
#include <gtest/gtest.h>

#include <canopy/exr.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "test_host.h"

using namespace canopy;
namespace fs = std::filesystem;

namespace {

const std::string kRunner = CANOPY_RUNNER_PATH;
// A small still tree (strength 0: every pose is the rest pose, as `canopy render --wind 0` draws it).
const std::string kScene = " --width 64 --height 48 --leaves 300 --seed 3 --wind 0 --no-bake --validation";

// With CANOPY_SYNC_VALIDATION=1 (ctest sets it) the test runs the runner under synchronization validation too; with
// --validation any validation ERROR fails the run.
int run(const std::string& args, std::string* err) {
    const std::string layerEnables = test::env("CANOPY_SYNC_VALIDATION", "0") == "1"
                                         ? "VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT "
                                         : "";
    return test::runCommand(layerEnables + kRunner + " " + args, err);
}

struct Aov {
    uint32_t width = 0, height = 0;
    std::vector<float> data;  // P.X P.Y P.Z class V0 per pixel
    float p(size_t i, int k) const { return data[i * 5 + size_t(k)]; }
    float surface(size_t i) const { return data[i * 5 + 3]; }
    float v(size_t i) const { return data[i * 5 + 4]; }
    size_t pixels() const { return size_t(width) * height; }
};

Aov readAov(const fs::path& path) {
    Aov aov;
    std::string error;
    EXPECT_EQ(exr::readExrChannels(path.string(), {"P.X", "P.Y", "P.Z", "class", "V0"}, &aov.width, &aov.height, &aov.data, &error),
              Result::Success)
        << error;
    return aov;
}

std::string vec3Text(const glm::vec3& v) {
    char text[96];
    std::snprintf(text, sizeof text, "%.9g,%.9g,%.9g", double(v.x), double(v.y), double(v.z));
    return text;
}

glm::vec3 turnedAboutY(const glm::vec3& v, float degrees) {
    return glm::vec3(glm::rotate(glm::mat4(1.f), glm::radians(degrees), glm::vec3(0, 1, 0)) * glm::vec4(v, 0.f));
}

// Foliage pixels (in both) whose V0 differs by more than `tolerance`, and the foliage pixels compared.
std::pair<size_t, size_t> foliageVDifferences(const Aov& a, const Aov& b, float tolerance) {
    size_t differ = 0, foliage = 0;
    if (a.pixels() != b.pixels()) return {0, 0};
    for (size_t i = 0; i < a.pixels(); ++i) {
        if (std::lround(a.surface(i)) != 1 || std::lround(b.surface(i)) != 1) continue;
        ++foliage;
        differ += std::abs(a.v(i) - b.v(i)) > tolerance;
    }
    return {differ, foliage};
}

fs::path animate(const std::string& name, const std::string& args, std::string* err) {
    const fs::path dir = test::processTempDir() / name;
    EXPECT_EQ(run("animate -o " + dir.string() + " --preview none --aov" + kScene + " " + args, err), 0) << *err;
    return dir;
}

}  // namespace

TEST(AnimateCli, LightTurnMovesTheSunEachFrame) {
    CANOPY_REQUIRE_DEVICE();
    const glm::vec3 start(-0.45f, -1.f, -0.35f);
    std::string err;
    const fs::path dir = animate("turn", "--frames 3 --light-dir " + vec3Text(start) + " --light-turn 20", &err);
    const fs::path rendered = test::processTempDir() / "turn_render_aov.exr";
    ASSERT_EQ(run("render -o " + (test::processTempDir() / "turn_render.png").string() + " --aov " + rendered.string() + kScene +
                      " --light-dir " + vec3Text(turnedAboutY(start, 40.f)),
                  &err),
              0)
        << err;
    const Aov first = readAov(dir / "aov_0000.exr"), last = readAov(dir / "aov_0002.exr"), reference = readAov(rendered);
    const auto [moved, foliage] = foliageVDifferences(first, last, 1e-3f);
    ASSERT_GT(foliage, 100u);
    EXPECT_GT(moved, foliage / 20) << "the sun turned 40 degrees between frame 0 and frame 2";
    const auto [wrong, compared] = foliageVDifferences(last, reference, 1e-4f);
    EXPECT_GT(compared, 100u);
    EXPECT_EQ(wrong, 0u) << "frame 2's V is the render's with the sun turned 40 degrees about +Y";
}

TEST(AnimateCli, CameraOrbitMovesTheCameraAboutItsTarget) {
    CANOPY_REQUIRE_DEVICE();
    const glm::vec3 position(6.f, 4.f, 7.f), target(0.f, 2.5f, 0.f);
    std::string err;
    const fs::path dir = animate("orbit",
                                 "--frames 2 --camera-pos " + vec3Text(position) + " --camera-target " + vec3Text(target) +
                                     " --camera-orbit 30",
                                 &err);
    const fs::path rendered = test::processTempDir() / "orbit_render_aov.exr";
    ASSERT_EQ(run("render -o " + (test::processTempDir() / "orbit_render.png").string() + " --aov " + rendered.string() + kScene +
                      " --camera-pos " + vec3Text(target + turnedAboutY(position - target, 30.f)) + " --camera-target " + vec3Text(target),
                  &err),
              0)
        << err;
    const Aov first = readAov(dir / "aov_0000.exr"), second = readAov(dir / "aov_0001.exr"), reference = readAov(rendered);
    ASSERT_EQ(second.pixels(), reference.pixels());
    size_t geometry = 0, wrong = 0, movedPixels = 0;
    for (size_t i = 0; i < second.pixels(); ++i) {
        if (std::lround(reference.surface(i)) == 0) continue;
        ++geometry;
        float worst = 0.f, fromFirst = 0.f;
        for (int k = 0; k < 3; ++k) {
            worst = std::max(worst, std::abs(second.p(i, k) - reference.p(i, k)));
            fromFirst = std::max(fromFirst, std::abs(second.p(i, k) - first.p(i, k)));
        }
        wrong += worst > 1e-4f;
        movedPixels += fromFirst > 1e-2f;
    }
    EXPECT_GT(geometry, 200u);
    EXPECT_EQ(wrong, 0u) << "frame 1's positions are those seen from the camera turned 30 degrees about the target";
    EXPECT_GT(movedPixels, geometry / 4) << "frame 1 is not frame 0's view";
}

TEST(AnimateCli, TemporalBlendsVWithItsHistory) {
    CANOPY_REQUIRE_DEVICE();
    std::string plainErr, temporalErr;
    const std::string args = "--frames 3 --light-turn 3";
    const fs::path plain = animate("plain", args, &plainErr);
    const fs::path temporal = animate("temporal", args + " --temporal --temporal-alpha 0.2", &temporalErr);
    EXPECT_NE(temporalErr.find("temporal V on (alpha 0.2"), std::string::npos) << temporalErr;
    EXPECT_NE(plainErr.find("temporal V off"), std::string::npos) << plainErr;
    const auto [firstDiffer, firstFoliage] = foliageVDifferences(readAov(plain / "aov_0000.exr"), readAov(temporal / "aov_0000.exr"), 1e-5f);
    EXPECT_GT(firstFoliage, 100u);
    EXPECT_EQ(firstDiffer, 0u) << "frame 0 has no history: the same V";
    const auto [lastDiffer, lastFoliage] = foliageVDifferences(readAov(plain / "aov_0002.exr"), readAov(temporal / "aov_0002.exr"), 1e-4f);
    EXPECT_GT(lastDiffer, lastFoliage / 50) << "frame 2's V is blended with its history";
}

TEST(AnimateCli, LightLookupReadsTheMapAsAsked) {
    CANOPY_REQUIRE_DEVICE();
    std::string err;
    const fs::path nearest = animate("nearest", "--frames 1", &err);
    const fs::path smooth = animate("smooth", "--frames 1 --light-lookup smooth", &err);
    EXPECT_NE(err.find("light lookup smooth"), std::string::npos) << err;
    const auto [differ, foliage] = foliageVDifferences(readAov(nearest / "aov_0000.exr"), readAov(smooth / "aov_0000.exr"), 1e-4f);
    EXPECT_GT(foliage, 100u);
    EXPECT_GT(differ, foliage / 50) << "smooth reads 4x4 texels, not the nearest one";
}

TEST(AnimateCli, AovWritesOneExrPerFrameAndTheFlicker) {
    CANOPY_REQUIRE_DEVICE();
    std::string err;
    const fs::path dir = animate("aov", "--frames 3 --light-turn 1", &err);
    for (int f = 0; f < 3; ++f) {
        const Aov aov = readAov(dir / ("aov_000" + std::to_string(f) + ".exr"));
        EXPECT_EQ(aov.width, 64u);
        EXPECT_EQ(aov.height, 48u);
        EXPECT_TRUE(fs::exists(dir / ("aov_000" + std::to_string(f) + ".json")));
    }
    EXPECT_FALSE(fs::exists(dir / "aov_0003.exr"));
    const size_t at = err.find("foliage flicker: mean |V0(f+1) - V0(f)| = ");
    ASSERT_NE(at, std::string::npos) << err;
    EXPECT_NE(err.find("of 2 frame pairs"), std::string::npos) << err;
    const double flicker = std::atof(err.c_str() + at + std::strlen("foliage flicker: mean |V0(f+1) - V0(f)| = "));
    EXPECT_GT(flicker, 0.0) << "the sun turned: V changed";
    EXPECT_LT(flicker, 1.0);
    const fs::path none = test::processTempDir() / "no_aov";
    ASSERT_EQ(run("animate -o " + none.string() + " --preview none --frames 1" + kScene, &err), 0) << err;
    EXPECT_FALSE(fs::exists(none / "aov_0000.exr")) << "AOVs only when asked";
}

TEST(AnimateCli, RefusesBadSequenceOptionsByName) {
    const std::pair<std::string, std::string> cases[] = {{"--light-turn nan", "--light-turn"},
                                                         {"--light-turn 200", "--light-turn"},
                                                         {"--camera-orbit inf", "--camera-orbit"},
                                                         {"--camera-orbit -181", "--camera-orbit"},
                                                         {"--temporal --temporal-alpha 0", "--temporal-alpha"},
                                                         {"--temporal-alpha 0.5", "--temporal-alpha"},
                                                         {"--temporal --temporal-reject -1", "--temporal-reject"},
                                                         {"--light-dir 0,0,0", "--light-dir"},
                                                         {"--light-dir 1,2", "--light-dir"},
                                                         {"--light-lookup bilinear", "--light-lookup"},
                                                         {"--camera-pos 1,1,1 --camera-target 1,1,1", "--camera-pos"}};
    for (const auto& [args, name] : cases) {
        const fs::path dir = test::processTempDir() / "refused";
        std::string err;
        EXPECT_NE(run("animate -o " + dir.string() + " --frames 2 --width 8 --height 8 --leaves 10 --aov " + args, &err), 0) << args;
        EXPECT_NE(err.find(name), std::string::npos) << args << ": " << err;
        EXPECT_FALSE(fs::exists(dir)) << args << ": nothing written";
    }
}
