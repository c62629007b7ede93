// The runner under wind (issue 14, item 3), through the `canopy` executable:
//   * `canopy render --wind S,DIR --time T --save-posed POSED.glb` writes the scene the light map of
//     that frame was made from: loaded back, its positions are the CPU twin's pose of the same tree
//     (canopy::scene::poseScene) bit for bit, with the same leaves and classes;
//   * `canopy animate -o DIR/ --frames N --fps F` writes N PNG frames that change from frame to frame
//     and an animated WebP whose N frames decode (libwebpdemux) to the PNGs' size;
//   * bad wind options are refused by name, writing nothing.
#include <gtest/gtest.h>

#include <canopy/gltf.h>
#include <canopy/scene_wind.h>

#include <webp/demux.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "image_io.h"
#include "test_host.h"

using namespace canopy;
namespace fs = std::filesystem;

namespace {

const std::string kRunner = CANOPY_RUNNER_PATH;

int run(const std::string& args, std::string* err) { return test::runCommand(kRunner + " " + args, err); }

}  // namespace

TEST(WindCli, SavePosedIsTheTwinsPose) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path dir = test::processTempDir() / "posed";
    fs::create_directories(dir);
    const std::string png = (dir / "frame.png").string(), glb = (dir / "posed.glb").string();
    std::string err;
    ASSERT_EQ(run("render -o " + png + " --width 64 --height 48 --leaves 300 --seed 4 --wind 1.7,35 --gust 0.5 --time 12.25 --save-posed " +
                      glb + " --validation",
                  &err),
              0)
        << err;
    scene::Scene loaded;
    std::string error;
    ASSERT_EQ(gltf::loadScene(glb, {}, &loaded, &error), Result::Success) << error;
    scene::ProceduralTreeParams params;
    params.leafCount = 300;
    params.seed = 4;
    const scene::Scene tree = scene::makeProceduralTree(params);
    WindDesc wind;
    wind.time = 12.25;
    wind.strength = 1.7f;
    wind.gust = 0.5f;
    const double a = 35.0 * 3.141592653589793 / 180.0;
    wind.direction[0] = float(std::cos(a));
    wind.direction[1] = 0.f;
    wind.direction[2] = float(std::sin(a));
    const scene::Scene posed = scene::poseScene(tree, scene::computeWindWeights(tree), wind);
    ASSERT_EQ(loaded.primitives.size(), posed.primitives.size());
    ASSERT_EQ(loaded.leaves.size(), posed.leaves.size());
    size_t moved = 0;
    for (size_t p = 0; p < posed.primitives.size(); ++p) {
        const auto& got = loaded.primitives[p].positions;
        const auto& want = posed.primitives[p].positions;
        ASSERT_EQ(got.size(), want.size());
        EXPECT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(glm::vec3)), 0) << "primitive " << p;
        EXPECT_EQ(loaded.primitives[p].surface, posed.primitives[p].surface);
        for (size_t v = 0; v < want.size(); ++v) moved += want[v] != tree.primitives[p].positions[v];
    }
    EXPECT_GT(moved, 1000u) << "the file holds a pose, not the rest";
}

TEST(WindCli, AnimateWritesFramesAndAWebp) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path dir = test::processTempDir() / "anim";
    std::string err;
    ASSERT_EQ(run("animate -o " + dir.string() + " --frames 3 --fps 6 --width 80 --height 60 --leaves 400 --wind 2 --rebake-per-frame 32 --validation",
                  &err),
              0)
        << err;
    std::vector<std::vector<uint8_t>> frames;
    for (int f = 0; f < 3; ++f) {
        uint32_t w = 0, h = 0;
        std::vector<uint8_t> rgba;
        std::string error;
        const fs::path path = dir / ("frame_000" + std::to_string(f) + ".png");
        ASSERT_TRUE(image::readPng(path.string(), &w, &h, &rgba, &error)) << error;
        EXPECT_EQ(w, 80u);
        EXPECT_EQ(h, 60u);
        frames.push_back(std::move(rgba));
    }
    EXPECT_NE(frames[0], frames[1]) << "the tree moves between frames";
    EXPECT_NE(frames[1], frames[2]);
    EXPECT_NE(err.find("re-bake per frame at N = 32"), std::string::npos) << err;
    std::ifstream in(dir / "preview.webp", std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    WebPData data{bytes.data(), bytes.size()};
    WebPAnimDecoderOptions options;
    ASSERT_TRUE(WebPAnimDecoderOptionsInit(&options));
    WebPAnimDecoder* decoder = WebPAnimDecoderNew(&data, &options);
    ASSERT_NE(decoder, nullptr) << "preview.webp does not decode";
    WebPAnimInfo info;
    ASSERT_TRUE(WebPAnimDecoderGetInfo(decoder, &info));
    EXPECT_EQ(info.canvas_width, 80u);
    EXPECT_EQ(info.canvas_height, 60u);
    EXPECT_EQ(info.frame_count, 3u);
    int decoded = 0, timestamp = 0;
    uint8_t* pixels = nullptr;
    while (WebPAnimDecoderHasMoreFrames(decoder) && WebPAnimDecoderGetNext(decoder, &pixels, &timestamp)) ++decoded;
    EXPECT_EQ(decoded, 3);
    EXPECT_EQ(timestamp, 500) << "three frames at 6 fps end at 500 ms";
    WebPAnimDecoderDelete(decoder);
}

TEST(WindCli, RefusesBadWindOptionsByName) {
    const fs::path dir = test::processTempDir() / "bad";
    fs::create_directories(dir);
    const std::string png = (dir / "x.png").string();
    const std::pair<std::string, std::string> cases[] = {{"--wind fast", "--wind"},
                                                         {"--wind -1", "--wind"},
                                                         {"--wind 1,north", "--wind"},
                                                         {"--wind 1 --gust 2", "--gust"},
                                                         {"--wind 1 --save-posed " + (dir / "p.gltf").string(), "--save-posed"}};
    for (const auto& [args, name] : cases) {
        std::string err;
        EXPECT_NE(run("render -o " + png + " --width 8 --height 8 --leaves 10 " + args, &err), 0) << args;
        EXPECT_NE(err.find(name), std::string::npos) << args << ": " << err;
        EXPECT_FALSE(fs::exists(png)) << args;
    }
    std::string err;
    EXPECT_NE(run("animate -o " + (dir / "a").string() + " --frames 2 --preview " + (dir / "a.gif").string(), &err), 0);
    EXPECT_NE(err.find("--preview"), std::string::npos) << err;
}
