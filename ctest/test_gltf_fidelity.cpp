// canopy::gltf fidelity: normal maps, metallic-roughness, KHR_texture_transform, instancing, and what
// is not supported named in one warning line.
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
// fidelity: normal maps, metallic-roughness, KHR_texture_transform, instancing, what is ignored
// ---------------------------------------------------------------------------------------------

TEST(GltfFidelity, TextureTransformFollowsTheSpecExample) {
    // KHR_texture_transform README: offset [0, 1], rotation pi/2, scale [0.5, 0.5] "utilizes only
    // the lower left quadrant of the source image, rotated clockwise 90 degrees".
    TextureTransform t;
    t.offset = {0.f, 1.f};
    t.rotation = 1.57079632679f;
    t.scale = {0.5f, 0.5f};
    const auto near = [](glm::vec2 a, glm::vec2 b) { return glm::length(a - b) < 1e-6f; };
    EXPECT_TRUE(near(t.apply({0, 0}), {0.f, 1.f}));
    EXPECT_TRUE(near(t.apply({1, 0}), {0.f, 0.5f}));
    EXPECT_TRUE(near(t.apply({0, 1}), {0.5f, 1.f}));
    EXPECT_TRUE(near(t.apply({1, 1}), {0.5f, 0.5f}));
    // "inverts the T axis": offset [0, 1], scale [1, -1].
    TextureTransform flip;
    flip.offset = {0.f, 1.f};
    flip.scale = {1.f, -1.f};
    EXPECT_TRUE(near(flip.apply({0.25f, 0.f}), {0.25f, 1.f}));
    EXPECT_TRUE(near(TextureTransform{}.apply({0.3f, 0.7f}), {0.3f, 0.7f}));
}

TEST(GltfFidelity, NormalMapMetallicRoughnessAndTransformAreLoaded) {
    const std::vector<uint8_t> rgba = {128, 128, 255, 255, 128, 128, 255, 255, 128, 128, 255, 255, 128, 128, 255, 255};
    GltfBuilder b;
    Quad q;
    const int normal = b.embeddedPngTexture(encodePng(2, 2, rgba));
    const int mr = b.embeddedPngTexture(encodePng(2, 2, rgba));
    const int base = b.embeddedPngTexture(encodePng(2, 2, rgba));
    const int mat = b.material(
        {{"name", "bark"},
         {"normalTexture", {{"index", normal}, {"scale", 0.7}, {"texCoord", 1}}},
         {"pbrMetallicRoughness",
          {{"metallicFactor", 0.2},
           {"roughnessFactor", 0.6},
           {"metallicRoughnessTexture", {{"index", mr}}},
           {"baseColorTexture",
            {{"index", base},
             {"extensions", {{"KHR_texture_transform", {{"offset", {0.25, 0.5}}, {"rotation", 0.3}, {"scale", {2, 3}}, {"texCoord", 1}}}}}}}}}});
    b.doc["extensionsUsed"] = {"KHR_texture_transform"};
    json attrs = quadAttributes(b, q);
    attrs["TEXCOORD_1"] = b.floats({0, 0, 2, 0, 2, 2, 0, 2}, "VEC2", 2);
    b.node({{"mesh", b.mesh("trunk", attrs, b.indices(q.idx), mat)}}, true);
    const Scene s = loadOk(b.write(tempDir(), "fidelity.glb", true));
    ASSERT_EQ(s.materials.size(), 1u);
    const Material& m = s.materials[0];
    EXPECT_EQ(m.normalTexture, normal);
    EXPECT_FLOAT_EQ(m.normalScale, 0.7f);
    EXPECT_EQ(m.normalTexCoord, 1);
    EXPECT_FLOAT_EQ(m.metallic, 0.2f);
    EXPECT_FLOAT_EQ(m.roughness, 0.6f);
    EXPECT_EQ(m.metallicRoughnessTexture, mr);
    EXPECT_EQ(m.baseColorTexture, base);
    EXPECT_TRUE(m.baseColorTransform.present);
    EXPECT_EQ(m.baseColorTransform.offset, glm::vec2(0.25f, 0.5f));
    EXPECT_EQ(m.baseColorTransform.scale, glm::vec2(2.f, 3.f));
    EXPECT_FLOAT_EQ(m.baseColorTransform.rotation, 0.3f);
    EXPECT_EQ(m.baseColorTexCoord, 1) << "the extension's texCoord overrides the textureInfo's";
    const Primitive& p = s.primitives[0];
    ASSERT_EQ(p.texcoords1.size(), 4u);
    EXPECT_EQ(p.texcoords1[2], glm::vec2(2.f, 2.f));
    // No TANGENT: generated from TEXCOORD_1 (the normal map's set): u grows along +x, v along +y.
    ASSERT_EQ(p.tangents.size(), 4u);
    EXPECT_TRUE(p.tangentsGenerated);
    for (const glm::vec4& t : p.tangents) {
        expectVecNear(glm::vec3(t), {1.f, 0.f, 0.f}, 1e-5f, "generated tangent");
        // bitangent = cross(N, T) * w must point where v grows (+y): cross(+z, +x) = +y, so w = +1.
        EXPECT_EQ(t.w, 1.f);
    }
}

TEST(GltfFidelity, TangentsFromTheFileFollowTheNodeAndMirrors) {
    GltfBuilder b;
    Quad q;
    json attrs = quadAttributes(b, q);
    attrs["TANGENT"] = b.floats({1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1}, "VEC4", 4);
    const int mesh = b.mesh("trunk", attrs, b.indices(q.idx), -1);
    b.node({{"mesh", mesh}, {"rotation", {0, 0, std::sqrt(0.5), std::sqrt(0.5)}}}, true);  // +90 deg about Z
    b.node({{"mesh", mesh}, {"scale", {-1, 1, 1}}}, true);                                 // mirror in x
    const Scene s = loadOk(b.write(tempDir(), "tangents.gltf", false));
    ASSERT_EQ(s.primitives.size(), 2u);
    for (const glm::vec4& t : s.primitives[0].tangents) {
        expectVecNear(glm::vec3(t), {0.f, 1.f, 0.f}, 1e-6f, "rotated tangent");
        EXPECT_EQ(t.w, 1.f);
    }
    EXPECT_FALSE(s.primitives[0].tangentsGenerated);
    for (const glm::vec4& t : s.primitives[1].tangents) {
        expectVecNear(glm::vec3(t), {-1.f, 0.f, 0.f}, 1e-6f, "mirrored tangent");
        EXPECT_EQ(t.w, -1.f) << "a mirror flips the frame's handedness";
    }
}

// EXT_mesh_gpu_instancing and one node per instance give the same primitives (positions
// bit-identical), each keeping its mesh/node/instance identity.
TEST(GltfFidelity, GpuInstancingMatchesNodeInstancing) {
    const std::vector<float> t = {0, 0, 0, 3, 0, 1, -2, 1, 4};
    const std::vector<float> r = {0, 0, 0, 1, 0, 0.38268343f, 0, 0.92387953f, 0.5f, 0.5f, 0.5f, 0.5f};
    const std::vector<float> sc = {1, 1, 1, 2, 2, 2, 0.5f, 1, 1.5f};
    Quad q;
    GltfBuilder gpu;
    json gpuNode = {{"mesh", gpu.mesh("leaves", quadAttributes(gpu, q), gpu.indices(q.idx), -1)}, {"translation", {1, 2, 3}}};
    gpuNode["extensions"] = {{"EXT_mesh_gpu_instancing",
                              {{"attributes",
                                {{"TRANSLATION", gpu.floats(t, "VEC3", 3)}, {"ROTATION", gpu.floats(r, "VEC4", 4)}, {"SCALE", gpu.floats(sc, "VEC3", 3)}}}}}};
    gpu.node(gpuNode, true);
    gpu.doc["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
    GltfBuilder nodes;
    const int mesh = nodes.mesh("leaves", quadAttributes(nodes, q), nodes.indices(q.idx), -1);
    json children = json::array();
    for (int i = 0; i < 3; ++i)
        children.push_back(nodes.node({{"mesh", mesh},
                                       {"translation", {t[3 * i], t[3 * i + 1], t[3 * i + 2]}},
                                       {"rotation", {r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]}},
                                       {"scale", {sc[3 * i], sc[3 * i + 1], sc[3 * i + 2]}}},
                                      false));
    nodes.node({{"translation", {1, 2, 3}}, {"children", children}}, true);
    const Scene a = loadOk(gpu.write(tempDir(), "gpu_instances.glb", true));
    const Scene b = loadOk(nodes.write(tempDir(), "node_instances.glb", true));
    ASSERT_EQ(a.primitives.size(), 3u);
    ASSERT_EQ(b.primitives.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(a.primitives[i].positions, b.primitives[i].positions) << "instance " << i;
        EXPECT_EQ(a.primitives[i].gltfInstance, int(i));
        EXPECT_EQ(a.primitives[i].gltfNode, 0);
        EXPECT_EQ(a.primitives[i].gltfMesh, 0);
        EXPECT_EQ(b.primitives[i].gltfInstance, -1);
        EXPECT_EQ(a.primitives[i].world, b.primitives[i].world);
    }
    // Instance 1: scale 2, 45 deg about Y, then (3, 0, 1), then the node's (1, 2, 3): local (1, 0, 0) ->
    // (2 cos45, 0, -2 sin45) + (4, 2, 4).
    expectVecNear(a.primitives[1].positions[1], {4.f + std::sqrt(2.f), 2.f, 4.f - std::sqrt(2.f)}, 1e-5f, "instance 1 vertex 1");
    EXPECT_EQ(a.leaves.size(), 3u);
}

TEST(GltfFidelity, WhatIsNotSupportedIsNamedInOneWarningLine) {
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    const int mat = b.material({{"name", "leaf"},
                                {"emissiveFactor", {1, 0, 0}},
                                {"occlusionTexture", {{"index", 0}}},
                                {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}, {"texCoord", 3}}}}}});
    b.doc["images"] = {{{"uri", "nothing.png"}}};
    b.doc["textures"] = {{{"source", 0}, {"sampler", 0}}};
    b.doc["samplers"] = {{{"wrapS", 33071}}};
    const int leaves = b.mesh("leaves", attrs, b.indices(q.idx), mat);
    b.mesh("lines", attrs, b.indices(q.idx), -1, 1);
    b.doc["meshes"][0]["primitives"][0]["targets"] = {{{"POSITION", attrs["POSITION"]}}};
    b.node({{"mesh", leaves}}, true);
    b.node({{"mesh", 1}, {"translation", {3, 0, 0}}}, true);
    b.doc["extensionsUsed"] = {"KHR_lights_punctual", "KHR_texture_transform"};
    b.doc["animations"] = {{{"channels", json::array()}, {"samplers", json::array()}}};
    b.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}}};
    const Scene s = loadOk(b.write(tempDir(), "unsupported.gltf", false));
    std::vector<std::string> lines;
    for (const std::string& w : s.warnings)
        if (w.rfind("not supported, ignored: ", 0) == 0) lines.push_back(w);
    ASSERT_EQ(lines.size(), 1u) << "one line";
    std::printf("%s\n", lines[0].c_str());
    for (const char* what : {"extension KHR_lights_punctual", "emission (1 materials)", "occlusion textures (1 materials)",
                             "textures on TEXCOORD_2 or above (1 materials)", "LINES in mesh 'lines' primitive 0", "morph targets (mesh 'leaves' primitive 0)", "animations (1)",
                             "cameras (1)", "sampler wrap modes other than REPEAT (1 samplers)"})
        EXPECT_NE(lines[0].find(what), std::string::npos) << what;
    EXPECT_EQ(lines[0].find("KHR_texture_transform"), std::string::npos) << "supported extensions are not listed";
    EXPECT_EQ(s.primitives.size(), 1u) << "the LINES primitive is skipped";
}
