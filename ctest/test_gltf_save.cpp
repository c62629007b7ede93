// canopy::gltf saving: the save -> load round trip keeps baked values exactly, failures leave no
// output, and the baked file records classes, settings and generator (.glb and .gltf with files beside it).
#include <canopy/gltf.h>

#include <gtest/gtest.h>

#include "gltf_test_assets.h"
#include "test_host.h"
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>

#include "gltf_test_helpers.h"

using namespace canopy;
using namespace canopy::scene;
using namespace canopy::gltf_test;

// ---------------------------------------------------------------------------------------------
// save -> load
// ---------------------------------------------------------------------------------------------

void fillBaked(Scene& s) {
    for (Primitive& p : s.primitives) {
        if (p.surface != SurfaceClass::Foliage) continue;
        const size_t n = p.positions.size();
        p.ambientFront.resize(n);
        p.ambientBack.resize(n);
        p.visibility.resize(n);
        for (size_t v = 0; v < n; ++v) {
            // Values that do not survive any rounding to fewer bits.
            p.ambientFront[v] = glm::vec3(0.1f + 1e-7f * float(v), 0.333333f, float(v) / 7.f);
            p.ambientBack[v] = glm::vec3(float(v) / 3.f, 0.7f, 1e-3f);
            p.visibility[v] = glm::vec2(float(12345 + v), float(v));
        }
    }
}

void expectSameBaked(const Scene& a, const Scene& b) {
    ASSERT_EQ(a.primitives.size(), b.primitives.size());
    for (size_t i = 0; i < a.primitives.size(); ++i) {
        const Primitive &p = a.primitives[i], &q = b.primitives[i];
        ASSERT_EQ(p.positions.size(), q.positions.size());
        EXPECT_EQ(p.positions, q.positions) << p.name;
        EXPECT_EQ(p.indices, q.indices);
        if (p.surface != SurfaceClass::Foliage) continue;
        EXPECT_EQ(p.ambientFront, q.ambientFront) << p.name;
        EXPECT_EQ(p.ambientBack, q.ambientBack) << p.name;
        EXPECT_EQ(p.visibility, q.visibility) << p.name;
    }
    EXPECT_EQ(a.leaves.size(), b.leaves.size());
}

TEST(GltfSave, RoundTripKeepsBakedValuesExactly) {
    // One foliage primitive without COLOR_0 (front term goes to COLOR_0) and one with (to _CANOPY_AO).
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    json withColor = attrs;
    withColor["COLOR_0"] = b.floats({1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0}, "VEC3", 3);
    b.node({{"mesh", b.mesh("leaves_a", attrs, b.indices(q.idx), -1)}}, true);
    b.node({{"mesh", b.mesh("leaves_b", withColor, b.indices(q.idx), -1)}, {"translation", {3, 0, 0}}}, true);
    b.node({{"mesh", b.mesh("trunk", attrs, b.indices(q.idx), -1)}, {"translation", {6, 0, 0}}}, true);
    const fs::path input = b.write(tempDir(), "roundtrip_in.gltf", false);
    Scene s = loadOk(input);
    fillBaked(s);
    for (const char* outName : {"roundtrip_out.glb", "roundtrip_out.gltf"}) {
        const fs::path out = tempDir() / outName;
        std::string error;
        ASSERT_EQ(gltf::saveScene(input.string(), s, out.string(), &error), Result::Success) << error;
        const Scene r = loadOk(out);
        expectSameBaked(s, r);
        EXPECT_EQ(r.primitives[1].colors[0], glm::vec4(1, 0, 0, 1)) << "an existing COLOR_0 is kept";
        // Saving the re-loaded file again keeps everything (COLOR_0 recognised as our front term).
        Scene again = r;
        for (auto& v : again.primitives[0].ambientFront) v *= 0.5f;
        const fs::path out2 = tempDir() / (std::string("again_") + outName);
        ASSERT_EQ(gltf::saveScene(out.string(), again, out2.string(), &error), Result::Success) << error;
        expectSameBaked(again, loadOk(out2));
        // No temporary files left behind.
        for (const auto& e : fs::directory_iterator(tempDir())) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
    }
    // The GLB has POSITION min/max, 4-byte aligned views and every accessor inside its view.
    const std::vector<uint8_t> glb = readFile(tempDir() / "roundtrip_out.glb");
    ASSERT_GT(glb.size(), 20u);
    uint32_t jsonLength;
    std::memcpy(&jsonLength, &glb[12], 4);
    const json doc = json::parse(std::string(glb.begin() + 20, glb.begin() + 20 + jsonLength));
    for (const auto& mesh : doc["meshes"])
        for (const auto& prim : mesh["primitives"]) {
            const auto& pa = doc["accessors"][prim["attributes"]["POSITION"].get<size_t>()];
            EXPECT_TRUE(pa.contains("min") && pa.contains("max"));
        }
    for (const auto& v : doc["bufferViews"]) EXPECT_EQ(v.value("byteOffset", 0u) % 4, 0u);
    EXPECT_EQ(doc["buffers"].size(), 1u);
    EXPECT_FALSE(doc["buffers"][0].contains("uri")) << "GLB buffer is the BIN chunk";
}

// One leaf mesh drawn by three nodes: each instance bakes to its own values, and the saved file keeps
// all three (the first node keeps the mesh, the others get copies sharing the geometry accessors).
TEST(GltfSave, InstancedMeshKeepsEveryInstancesBake) {
    GltfBuilder b;
    Quad q;
    const int leaves = b.mesh("leaves", quadAttributes(b, q), b.indices(q.idx), -1);
    b.node({{"mesh", leaves}}, true);
    const int parent = b.node({{"translation", {3, 0, 0}}, {"children", json::array()}}, true);
    b.doc["nodes"][size_t(parent)]["children"].push_back(b.node({{"mesh", leaves}, {"translation", {0, 2, 0}}}, false));
    b.node({{"mesh", leaves}, {"translation", {-3, 0, 0}}}, true);
    const fs::path input = b.write(tempDir(), "instanced_in.glb", true);
    Scene s = loadOk(input);
    ASSERT_EQ(s.primitives.size(), 3u);
    fillBaked(s);
    for (size_t i = 0; i < s.primitives.size(); ++i)
        for (glm::vec3& v : s.primitives[i].ambientFront) v.y = 0.1f * float(i + 1);  // a different bake per instance
    const fs::path out = tempDir() / "instanced_out.glb";
    std::string error;
    ASSERT_EQ(gltf::saveScene(input.string(), s, out.string(), &error), Result::Success) << error;
    const Scene r = loadOk(out);
    expectSameBaked(s, r);
    // Saving again from the written file changes nothing: every node now has its own mesh.
    const fs::path out2 = tempDir() / "instanced_again.glb";
    ASSERT_EQ(gltf::saveScene(out.string(), r, out2.string(), &error), Result::Success) << error;
    expectSameBaked(s, loadOk(out2));
    const std::vector<uint8_t> glb = readFile(out);
    uint32_t jsonLength;
    std::memcpy(&jsonLength, &glb[12], 4);
    const json doc = json::parse(std::string(glb.begin() + 20, glb.begin() + 20 + jsonLength));
    EXPECT_EQ(doc["meshes"].size(), 3u);
    EXPECT_EQ(doc["meshes"][1]["primitives"][0]["attributes"]["POSITION"], doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"])
        << "copies share the geometry accessors";
}

TEST(GltfSave, BirchRoundTripEmbedsImages) {
    const gltf::LoadOptions opt;
    Scene s = loadOk(birchPath(), opt);
    fillBaked(s);
    const fs::path out = tempDir() / "birch_baked.glb";
    std::string error;
    ASSERT_EQ(gltf::saveScene(birchPath().string(), s, out.string(), &error), Result::Success) << error;
    const Scene r = loadOk(out, opt);
    expectSameBaked(s, r);
    ASSERT_EQ(r.textures.size(), 1u) << "the leaf texture travels inside the GLB";
    EXPECT_EQ(r.textures[0].rgba, s.textures[0].rgba);
}

TEST(GltfSave, FailuresLeaveNoOutput) {
    GltfBuilder b;
    Quad q;
    b.node({{"mesh", b.mesh("leaf", quadAttributes(b, q), b.indices(q.idx), -1)}}, true);
    const fs::path input = b.write(tempDir(), "save_in.glb", true);
    Scene s = loadOk(input);
    fillBaked(s);
    std::string error;
    const fs::path badExt = tempDir() / "out.obj";
    EXPECT_EQ(gltf::saveScene(input.string(), s, badExt.string(), &error), Result::InvalidArgument);
    EXPECT_NE(error.find(badExt.string()), std::string::npos) << error;
    EXPECT_FALSE(fs::exists(badExt));
    const fs::path noDir = tempDir() / "no_such_dir" / "out.glb";
    EXPECT_EQ(gltf::saveScene(input.string(), s, noDir.string(), &error), Result::InvalidArgument);
    EXPECT_FALSE(fs::exists(noDir));
    // A scene that does not match the input (different vertex count) is refused.
    Scene wrong = s;
    wrong.primitives[0].ambientFront.push_back(glm::vec3(0));
    const fs::path out = tempDir() / "mismatch.glb";
    EXPECT_EQ(gltf::saveScene(input.string(), wrong, out.string(), &error), Result::InvalidArgument);
    EXPECT_FALSE(fs::exists(out));
    EXPECT_EQ(gltf::saveScene((tempDir() / "gone.glb").string(), s, out.string(), &error), Result::InvalidArgument);
    EXPECT_NE(error.find("gone.glb"), std::string::npos) << error;
}


// ---------------------------------------------------------------------------------------------
// the baked file: layout, what it records, .gltf with files beside it
// ---------------------------------------------------------------------------------------------

namespace {

size_t countFilesContaining(const fs::path& dir, const std::string& part) {
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.path().filename().string().find(part) != std::string::npos;
    return n;
}

}  // namespace

TEST(GltfSave, BakedFileRecordsClassesSettingsAndGenerator) {
    fs::create_directories(tempDir() / "recorded");
    const fs::path input = canopy::test::writeMadeUpTree(tempDir(), "recorded_in.glb", canopy::test::FoliageEvidence::AlphaTexture, true);
    gltf::LoadOptions o;
    o.rules.addOverrides({}, {"Object_3"}, {});  // the rock, forced to occluder
    Scene s = loadOk(input, o);
    ASSERT_EQ(s.primitives[3].surface, SurfaceClass::Occluder);
    fillBaked(s);  // front values up to 599/7: far outside [0, 1]
    gltf::SaveOptions save;
    save.bakeSettings = {{"resolution", "256"}, {"normalisation", "per-leaf"}, {"environment", "[1,0.5,0.25]"}};
    const fs::path out = tempDir() / "recorded" / "baked tree.gltf";  // a space: the .bin URI is percent-encoded
    std::string error;
    ASSERT_EQ(gltf::saveScene(input.string(), s, out.string(), save, &error), Result::Success) << error;
    EXPECT_EQ(countFilesContaining(tempDir() / "recorded", ".tmp"), 0u) << "no temporaries left";

    const json doc = canopy::test::readGltfJson(out);
    EXPECT_EQ(doc["asset"]["generator"].get<std::string>().rfind("Canopy 0.1.0", 0), 0u) << doc["asset"];
    EXPECT_EQ(doc["asset"]["version"], "2.0");
    EXPECT_EQ(doc["asset"]["copyright"], "CC0 1.0, a Canopy test asset") << "the input's copyright is kept";
    ASSERT_EQ(doc["buffers"].size(), 1u);
    EXPECT_EQ(doc["buffers"][0]["uri"], "baked%20tree.bin");
    EXPECT_EQ(doc["buffers"][0]["byteLength"].get<size_t>(), fs::file_size(tempDir() / "recorded" / "baked tree.bin"));
    EXPECT_TRUE(doc["images"][0].contains("bufferView")) << "an image embedded in the input goes into the .bin";
    const json& bake = doc["extras"]["canopy"]["bake"];
    EXPECT_EQ(bake["resolution"], 256);
    EXPECT_EQ(bake["normalisation"], "per-leaf");
    EXPECT_EQ(bake["environment"], json::array({1, 0.5, 0.25}));
    EXPECT_EQ(doc["meshes"][0]["primitives"][0]["extras"]["canopy"]["class"], "foliage");
    EXPECT_EQ(doc["meshes"][3]["primitives"][0]["extras"]["canopy"]["class"], "occluder");
    EXPECT_EQ(doc["meshes"][3]["primitives"][0]["extras"]["canopy"]["reason"], "override --occluder Object_3");
    // COLOR_0 in [0, 1], the scale beside it; the HDR term in _CANOPY_AO.
    const json& attributes = doc["meshes"][0]["primitives"][0]["attributes"];
    const json& color = doc["accessors"][attributes["COLOR_0"].get<size_t>()];
    const json& ao = doc["accessors"][attributes["_CANOPY_AO"].get<size_t>()];
    const float maxFront = 1199.f / 7.f;  // vertex 1199 of 1200, z component
    EXPECT_FLOAT_EQ(ao["max"][2].get<float>(), maxFront);
    EXPECT_FLOAT_EQ(color["extras"]["canopy"]["scale"].get<float>(), maxFront);
    for (const json& v : color["max"]) EXPECT_LE(v.get<double>(), 1.0);
    for (const json& v : color["min"]) EXPECT_GE(v.get<double>(), 0.0);

    // Read back with no flags: the recorded classes win over what the geometry says, the values are exact.
    const Scene r = loadOk(out);
    EXPECT_EQ(r.primitives[3].surface, SurfaceClass::Occluder);
    EXPECT_EQ(r.primitives[3].classReason, "recorded in the file (override --occluder Object_3)");
    expectSameBaked(s, r);
    ASSERT_EQ(r.bakeSettings.size(), 3u);
    const auto setting = [&](const std::string& name) {
        for (const auto& [key, value] : r.bakeSettings)
            if (key == name) return value;
        return std::string("(absent)");
    };
    EXPECT_EQ(setting("resolution"), "256");
    EXPECT_EQ(setting("normalisation"), "\"per-leaf\"") << "JSON text";
    // A further save recognises its own COLOR_0 and replaces it.
    Scene again = r;
    for (glm::vec3& v : again.primitives[0].ambientFront) v *= 0.001f;
    const fs::path out2 = tempDir() / "recorded" / "again.glb";
    ASSERT_EQ(gltf::saveScene(out.string(), again, out2.string(), &error), Result::Success) << error;
    const Scene r2 = loadOk(out2);
    EXPECT_EQ(r2.primitives[3].classReason, "recorded in the file (override --occluder Object_3)") << "baking twice adds nothing";
    EXPECT_EQ(r2.primitives[0].ambientFront, again.primitives[0].ambientFront);
    EXPECT_EQ(r2.primitives[0].colors.size(), r2.primitives[0].positions.size());
    for (size_t v = 0; v < r2.primitives[0].colors.size(); ++v)
        EXPECT_EQ(glm::vec3(r2.primitives[0].colors[v]), again.primitives[0].ambientFront[v]) << "values within [0, 1] are kept unscaled";
}

TEST(GltfSave, GltfOutputKeepsBufferAndImagesBesideIt) {
    Scene s = loadOk(birchPath());
    fillBaked(s);
    const fs::path dir = tempDir() / "birch_out";
    fs::create_directories(dir);
    const fs::path out = dir / "birch_baked.gltf";
    std::string error;
    ASSERT_EQ(gltf::saveScene(birchPath().string(), s, out.string(), &error), Result::Success) << error;
    const json doc = canopy::test::readGltfJson(out);
    EXPECT_EQ(doc["buffers"][0]["uri"], "birch_baked.bin");
    EXPECT_EQ(doc["images"][0]["uri"], "textures/Leaves_diffuse.png");
    EXPECT_EQ(doc["images"][1]["uri"], "textures/Material.002_diffuse.png") << "a missing image keeps its URI";
    EXPECT_EQ(readFile(dir / "textures" / "Leaves_diffuse.png"), readFile(birchPath().parent_path() / "textures" / "Leaves_diffuse.png"));
    EXPECT_LT(fs::file_size(out), 100000u) << "the JSON does not embed the buffers";
    EXPECT_EQ(doc["asset"]["generator"], "Canopy 0.1.0 (from Sketchfab-12.68.0)");
    EXPECT_EQ(doc["asset"]["extras"]["author"], "restlessmonkey (https://sketchfab.com/restlessmonkey)") << "the input's asset is kept";
    const Scene r = loadOk(out);
    expectSameBaked(s, r);
    ASSERT_EQ(r.textures.size(), 1u);
    EXPECT_EQ(r.textures[0].rgba, s.textures[0].rgba);

    // A caller with its own temporaries (canopy bake): it hands out the side files' temporaries and renames them.
    std::vector<std::pair<std::string, std::string>> staged;
    gltf::SaveOptions options;
    options.finalPath = (dir / "final.gltf").string();
    options.stageSideFile = [&](const std::string& path) {
        staged.emplace_back(path + ".staged", path);
        return staged.back().first;
    };
    const fs::path temp = dir / ".final.partial.gltf";
    ASSERT_EQ(gltf::saveScene(birchPath().string(), s, temp.string(), options, &error), Result::Success) << error;
    ASSERT_EQ(staged.size(), 1u) << "the .bin (the texture is already there)";
    EXPECT_EQ(staged[0].second, (dir / "final.bin").string());
    EXPECT_TRUE(fs::exists(staged[0].first));
    EXPECT_FALSE(fs::exists(dir / "final.bin")) << "left for the caller to move";
    EXPECT_EQ(canopy::test::readGltfJson(temp)["buffers"][0]["uri"], "final.bin") << "named after the final path";
    fs::rename(staged[0].first, staged[0].second);
    fs::rename(temp, dir / "final.gltf");
    expectSameBaked(s, loadOk(dir / "final.gltf"));
}

TEST(GltfSave, GpuInstancesBecomeNodesWithTheirOwnBake) {
    Quad q;
    GltfBuilder b;
    json n = {{"mesh", b.mesh("leaves", quadAttributes(b, q), b.indices(q.idx), -1)}, {"translation", {0, 1, 0}}};
    n["extensions"] = {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", b.floats({0, 0, 0, 2, 0, 0, 4, 0, 0}, "VEC3", 3)}}}}}};
    b.node(n, true);
    b.doc["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
    const fs::path input = b.write(tempDir(), "gpu_bake_in.glb", true);
    Scene s = loadOk(input);
    ASSERT_EQ(s.primitives.size(), 3u);
    fillBaked(s);
    for (size_t i = 0; i < 3; ++i)
        for (glm::vec3& v : s.primitives[i].ambientBack) v.y = 0.25f * float(i + 1);
    const fs::path out = tempDir() / "gpu_bake_out.glb";
    std::string error;
    ASSERT_EQ(gltf::saveScene(input.string(), s, out.string(), &error), Result::Success) << error;
    const Scene r = loadOk(out);
    expectSameBaked(s, r);
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(r.primitives[i].positions, s.primitives[i].positions);
    const json doc = canopy::test::readGltfJson(out);
    EXPECT_FALSE(doc.contains("extensionsUsed")) << doc.value("extensionsUsed", json());
    EXPECT_EQ(doc["nodes"][0]["children"].size(), 3u);
    EXPECT_FALSE(doc["nodes"][0].contains("mesh"));
}
