// Output validity (issue 12): every file Canopy writes (canopy::gltf::saveScene and `canopy bake`,
// .glb and .gltf) passes the Khronos glTF-Validator (npm gltf-validator, pinned in
// ctest/gltf_tools/package.json) with no error or warning its input did not have, and three.js's
// GLTFLoader reads a baked GLB under Node. Skipped (CANOPY_NO_NODE) when node or the npm packages
// are not installed; scripts/install-deps installs both.
#include <canopy/gltf.h>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "gltf_test_assets.h"
#include "test_host.h"

using namespace canopy;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() { return canopy::test::processTempDir(); }

fs::path toolsDir() {
    const char* dir = std::getenv("CANOPY_GLTF_TOOLS");
    return dir ? fs::path(dir) : fs::path("ctest/gltf_tools");
}

fs::path assetsDir() {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return dir ? fs::path(dir) : fs::path("ctest/data");
}

// Appended, not `"'" + p.string()`: const char* + std::string makes GCC 12 at -O3 warn -Wrestrict inside
// libstdc++'s insert, a false positive (GCC bug 105329).
std::string quoted(const fs::path& p) {
    std::string out = "'";
    out += p.string();
    out += '\'';
    return out;
}

// Runs a shell command, its stdout (and with `withStderr` its stderr) into `out`; returns the exit status.
int run(const std::string& command, std::string* out, bool withStderr = false) {
    const fs::path file = tempDir() / "command_stdout.txt";
    const int status = std::system((command + " > " + quoted(file) + (withStderr ? " 2>&1" : "")).c_str());
    std::ifstream in(file);
    std::stringstream s;
    s << in.rdbuf();
    if (out) *out = s.str();
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool nodeToolsPresent() {
    if (run("node --version 2>/dev/null", nullptr) != 0) {
        std::printf("CANOPY_NO_NODE: node is not on PATH (scripts/install-deps installs Debian's nodejs and npm)\n");
        return false;
    }
    for (const char* package : {"gltf-validator", "three"})
        if (!fs::exists(toolsDir() / "node_modules" / package / "package.json")) {
            std::printf("CANOPY_NO_NODE: %s is not installed in %s (scripts/install-deps runs npm ci there)\n", package,
                        toolsDir().string().c_str());
            return false;
        }
    return true;
}

// One JSON object per file, in order.
std::vector<json> runNodeTool(const char* script, const std::vector<fs::path>& files) {
    std::string command = "node ";  // appended, as in quoted() (GCC bug 105329)
    command += quoted(toolsDir() / script);
    for (const fs::path& f : files) (command += ' ') += quoted(f);
    std::string out;
    EXPECT_EQ(run(command, &out), 0) << command;
    std::vector<json> reports;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);)
        if (!line.empty()) reports.push_back(json::parse(line));
    EXPECT_EQ(reports.size(), files.size()) << out;
    return reports;
}

// Every error and warning code of `output` also occurs in `input`, at most as often.
void expectNoNewIssues(const json& input, const json& output) {
    SCOPED_TRACE(output.value("file", std::string("?")));
    ASSERT_FALSE(output.contains("failure")) << output["failure"];
    std::printf("  %s: %d errors, %d warnings (input %d, %d)\n", output["file"].get<std::string>().c_str(), output["errors"].get<int>(),
                output["warnings"].get<int>(), input["errors"].get<int>(), input["warnings"].get<int>());
    for (auto it = output["codes"].begin(); it != output["codes"].end(); ++it) {
        const std::string& code = it.key();
        if (code[0] != 'E' && code[0] != 'W') continue;
        const int before = input["codes"].value(code, 0);
        EXPECT_LE(it->get<int>(), before) << code << " is new (input had " << before << "); first issues: " << output["first"].dump();
    }
}

// Baked values as a bake gives them: front and back terms up to 3 (an HDR environment), counts.
void fillBaked(scene::Scene& s) {
    for (scene::Primitive& p : s.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage) continue;
        const size_t n = p.positions.size();
        p.ambientFront.assign(n, glm::vec3(0.f));
        p.ambientBack.assign(n, glm::vec3(0.f));
        p.visibility.assign(n, glm::vec2(0.f));
        for (size_t v = 0; v < n; ++v) {
            const float t = float(v % 97) / 96.f;
            p.ambientFront[v] = glm::vec3(3.f * t, 1.5f * t, 0.2f);
            p.ambientBack[v] = glm::vec3(0.5f * t, 2.f * t, 0.f);
            p.visibility[v] = glm::vec2(float(v % 13), float(v % 7));
        }
    }
}

std::vector<fs::path> inputs() {
    using canopy::test::FoliageEvidence;
    const fs::path dir = tempDir() / "inputs";
    fs::create_directories(dir);
    return {assetsDir() / "birch" / "scene.gltf",
            assetsDir() / "quaternius-commontree1" / "CommonTree_1.gltf",
            canopy::test::writeMadeUpTree(dir, "alpha.glb", FoliageEvidence::AlphaTexture, true),
            canopy::test::writeMadeUpTree(dir, "cards.gltf", FoliageEvidence::CardGeometry, false, true),
            canopy::test::writeMadeUpTree(dir, "transmission.gltf", FoliageEvidence::DiffuseTransmission, false),
            canopy::test::writeProceduralTreeAsGltf(dir, "procedural.glb", true)};
}

}  // namespace

TEST(GltfValid, SavedFilesHaveNoIssueTheirInputDidNotHave) {
    if (!nodeToolsPresent()) GTEST_SKIP() << "node tools missing";
    std::vector<fs::path> files;
    for (const fs::path& in : inputs()) {
        scene::Scene s;
        std::string error;
        ASSERT_EQ(gltf::loadScene(in.string(), {}, &s, &error), Result::Success) << error;
        ASSERT_TRUE(s.hasFoliage()) << in;
        fillBaked(s);
        files.push_back(in);
        for (const char* ext : {".glb", ".gltf"}) {
            // Each output in its own folder: a .gltf brings its .bin and images along.
            const fs::path dir = tempDir() / "saved" / (in.stem().string() + (ext[3] == 'b' ? "_glb" : "_gltf"));
            fs::create_directories(dir);
            const fs::path out = dir / (in.stem().string() + "_baked" + ext);
            ASSERT_EQ(gltf::saveScene(in.string(), s, out.string(), &error), Result::Success) << error;
            files.push_back(out);
        }
    }
    const std::vector<json> reports = runNodeTool("validate.js", files);
    ASSERT_EQ(reports.size(), files.size());
    for (size_t i = 0; i < reports.size(); i += 3) {
        std::printf("%s: %d errors, %d warnings\n", files[i].string().c_str(), reports[i]["errors"].get<int>(),
                    reports[i]["warnings"].get<int>());
        expectNoNewIssues(reports[i], reports[i + 1]);
        expectNoNewIssues(reports[i], reports[i + 2]);
    }
    // The files made here are clean on input, so clean on output.
    for (size_t i = 6; i < reports.size(); ++i) {
        EXPECT_EQ(reports[i]["errors"], 0) << files[i] << ": " << reports[i]["first"];
        EXPECT_EQ(reports[i]["warnings"], 0) << files[i] << ": " << reports[i]["first"];
    }
}

#ifdef CANOPY_RUNNER_EXE
// `canopy bake` end to end: what it writes is valid, and reading it back needs no flags.
TEST(GltfValid, CanopyBakeOutputsHaveNoNewIssues) {
    if (!nodeToolsPresent()) GTEST_SKIP() << "node tools missing";
    const std::vector<fs::path> in = inputs();
    std::vector<fs::path> files;
    for (size_t i : {size_t(0), size_t(3), size_t(5)}) {
        files.push_back(in[i]);
        for (const char* ext : {".glb", ".gltf"}) {
            const fs::path dir = tempDir() / "baked" / (in[i].stem().string() + ext);
            fs::create_directories(dir);
            const fs::path out = dir / ("baked" + std::string(ext));
            std::string log;
            const int code =
                run(std::string("'") + CANOPY_RUNNER_EXE + "' bake " + quoted(in[i]) + " -o " + quoted(out) + " --resolution 32 -q --validation",
                    &log, true);
            if (code != 0 && log.find("no usable Vulkan device") != std::string::npos) {
                std::printf("CANOPY_NO_DEVICE: %s\n", log.c_str());
                GTEST_SKIP() << "no Vulkan device";
            }
            ASSERT_EQ(code, 0) << log;
            EXPECT_NE(log.find("class"), std::string::npos) << "the classification table is printed:\n" << log;
            files.push_back(out);
            // Read back with no flags: the classes are the ones the bake used, the settings are there.
            scene::Scene baked;
            std::string error;
            ASSERT_EQ(gltf::loadScene(out.string(), {}, &baked, &error), Result::Success) << error;
            EXPECT_TRUE(baked.hasBakedAmbient());
            for (const scene::Primitive& p : baked.primitives) EXPECT_EQ(p.classReason.rfind("recorded in the file", 0), 0u) << p.name;
            bool resolution = false;
            for (const auto& [name, value] : baked.bakeSettings) resolution |= name == "resolution" && value == "32";
            EXPECT_TRUE(resolution);
        }
    }
    const std::vector<json> reports = runNodeTool("validate.js", files);
    ASSERT_EQ(reports.size(), 9u);
    for (size_t i = 0; i < reports.size(); i += 3) {
        expectNoNewIssues(reports[i], reports[i + 1]);
        expectNoNewIssues(reports[i], reports[i + 2]);
    }
}

// `canopy bake` of an instanced forest (node instancing and EXT_mesh_gpu_instancing): each tree asset
// baked once, the baked values shared by every instance, and the file written with its instancing kept
// is as valid as its input.
TEST(GltfValid, InstancedBakeOutputsHaveNoNewIssues) {
    if (!nodeToolsPresent()) GTEST_SKIP() << "node tools missing";
    std::vector<fs::path> files;
    for (const bool gpuInstancing : {false, true}) {
        const fs::path dir = tempDir() / (gpuInstancing ? "forest-gpu" : "forest-nodes");
        fs::create_directories(dir);
        const fs::path in = canopy::test::writeInstancedForest(dir, "forest.glb", gpuInstancing, canopy::test::gridPlacements(2));
        files.push_back(in);
        for (const char* ext : {".glb", ".gltf"}) {
            const fs::path out = dir / ("baked" + std::string(ext));
            std::string log;
            const int code = run(std::string("'") + CANOPY_RUNNER_EXE + "' bake " + quoted(in) + " -o " + quoted(out) +
                                     " --resolution 32 -q --validation",
                                 &log, true);
            if (code != 0 && log.find("no usable Vulkan device") != std::string::npos) GTEST_SKIP() << "no Vulkan device";
            ASSERT_EQ(code, 0) << log;
            files.push_back(out);
        }
    }
    const std::vector<json> reports = runNodeTool("validate.js", files);
    ASSERT_EQ(reports.size(), 6u);
    for (size_t i = 0; i < reports.size(); i += 3) {
        expectNoNewIssues(reports[i], reports[i + 1]);
        expectNoNewIssues(reports[i], reports[i + 2]);
        EXPECT_EQ(reports[i + 1]["errors"], 0) << files[i + 1] << ": " << reports[i + 1]["first"];
    }
}
#endif

// three.js's GLTFLoader (the viewer most web users see) reads a baked GLB: the foliage gets the
// normalised COLOR_0 as `color` with vertexColors on, and the HDR terms as custom attributes.
TEST(GltfValid, ThreeJsLoadsABakedGlb) {
    if (!nodeToolsPresent()) GTEST_SKIP() << "node tools missing";
    const fs::path dir = tempDir() / "three";
    fs::create_directories(dir);
    const fs::path in = canopy::test::writeMadeUpTree(dir, "cards.glb", canopy::test::FoliageEvidence::CardGeometry, true);
    scene::Scene s;
    std::string error;
    ASSERT_EQ(gltf::loadScene(in.string(), {}, &s, &error), Result::Success) << error;
    fillBaked(s);
    const fs::path out = dir / "cards_baked.glb";
    ASSERT_EQ(gltf::saveScene(in.string(), s, out.string(), &error), Result::Success) << error;
    const std::vector<json> reports = runNodeTool("three_load.mjs", {in, out});
    ASSERT_EQ(reports.size(), 2u);
    ASSERT_FALSE(reports[1].contains("failure")) << reports[1];
    std::printf("three.js: %s\n", reports[1].dump().c_str());
    const json& meshes = reports[1]["meshes"];
    ASSERT_EQ(meshes.size(), 4u);
    EXPECT_EQ(meshes[0]["name"], "Object_0");
    EXPECT_EQ(meshes[0]["vertices"], 1200);
    EXPECT_EQ(meshes[0]["attributes"], json::array({"_canopy_ao", "_canopy_ao_back", "_canopy_visibility", "color", "normal", "position", "uv"}));
    EXPECT_EQ(meshes[0]["vertexColors"], true);
    EXPECT_EQ(meshes[1]["vertexColors"], false) << "the trunk is left as it was";
    EXPECT_EQ(reports[0]["meshes"][0]["vertexColors"], false) << "the input had no COLOR_0";
}
