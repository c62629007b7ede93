// canopy::gltf loading: files built by hand in the test (JSON + binary written here, independent of the
// loader) are loaded and checked against analytic values: node hierarchies, index types, materials and
// extensions, textures, bad inputs, and the birch asset. Saving, classification and fidelity are in
// test_gltf_save.cpp, test_gltf_classify.cpp and test_gltf_fidelity.cpp.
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
// transforms
// ---------------------------------------------------------------------------------------------

TEST(GltfLoad, ZUpCentimetreHierarchyBecomesYUpMetres) {
    for (bool glb : {false, true}) {
        GltfBuilder b;
        Quad q;
        for (float& p : q.positions) p *= 100.f;  // centimetres
        const int mat = b.material({{"name", "Leaves"}});
        const int mesh = b.mesh("leafcard", quadAttributes(b, q), b.indices(q.idx), mat);
        // Root: rotate -90 deg about X and scale 0.01 (column-major matrix), like Sketchfab's exports.
        const double c = 0.01;
        json rootMatrix = {c, 0, 0, 0, 0, 0, -c, 0, 0, c, 0, 0, 0, 0, 0, 1};
        const int child = b.node({{"mesh", mesh}, {"translation", {50, 0, 100}}, {"rotation", {0, 0, std::sqrt(0.5), std::sqrt(0.5)}}}, false);
        const int mid = b.node({{"children", {child}}, {"name", "Root"}}, false);
        b.node({{"children", {mid}}, {"matrix", rootMatrix}}, true);
        const Scene s = loadOk(b.write(tempDir(), glb ? "hier.glb" : "hier.gltf", glb));
        ASSERT_EQ(s.primitives.size(), 1u);
        const Primitive& p = s.primitives[0];
        EXPECT_EQ(p.surface, SurfaceClass::Foliage);
        ASSERT_EQ(p.positions.size(), 4u);
        // local (100,0,0): rotZ 90 -> (0,100,0); +T -> (50,100,100); *0.01 -> (.5,1,1); rotX -90 -> (.5,1,-1)
        expectVecNear(p.positions[1], {0.5f, 1.f, -1.f}, 1e-5f, "vertex 1");
        expectVecNear(p.positions[0], {0.5f, 1.f, 0.f}, 1e-5f, "vertex 0");
        // local (100,100,0): rotZ -> (-100,100,0); +T -> (-50,100,100); -> (-.5, 1, -1)
        expectVecNear(p.positions[2], {-0.5f, 1.f, -1.f}, 1e-5f, "vertex 2");
        // local +Z normal -> world +Y (up), still unit length
        for (const glm::vec3& n : p.normals) expectVecNear(n, {0.f, 1.f, 0.f}, 1e-5f, "normal");
        EXPECT_EQ(p.gltfNode, child);
        EXPECT_EQ(s.leaves.size(), 1u);
    }
}

TEST(GltfLoad, NormalsUseInverseTransposeAndMirrorsKeepWinding) {
    GltfBuilder b;
    // A plane spanned by (1,0,0) and (0,1,-1): normal (0,1,1)/sqrt2.
    const float r = float(1.0 / std::sqrt(2.0));
    std::vector<float> pos{0, 0, 0, 1, 0, 0, 0, 1, -1};
    std::vector<float> nrm{0, r, r, 0, r, r, 0, r, r};
    const int mesh = b.mesh("plane", {{"POSITION", b.floats(pos, "VEC3", 3)}, {"NORMAL", b.floats(nrm, "VEC3", 3)}}, -1, -1);
    b.node({{"mesh", mesh}, {"scale", {1, 4, 1}}}, true);
    b.node({{"mesh", mesh}, {"scale", {-1, 1, 1}}}, true);  // mirror
    const Scene s = loadOk(b.write(tempDir(), "normals.gltf", false));
    ASSERT_EQ(s.primitives.size(), 2u);
    // Scaled: edges (1,0,0) and (0,4,-1) -> normal (0,1,4)/sqrt17.
    const float k = float(1.0 / std::sqrt(17.0));
    expectVecNear(s.primitives[0].normals[0], {0.f, k, 4 * k}, 1e-5f, "scaled normal");
    for (const Primitive& p : s.primitives) {
        const glm::vec3 geo = glm::cross(p.positions[p.indices[1]] - p.positions[p.indices[0]],
                                         p.positions[p.indices[2]] - p.positions[p.indices[0]]);
        EXPECT_GT(glm::dot(geo, p.normals[0]), 0.f) << p.name << ": counter-clockwise must stay the front";
    }
    // The mirrored instance is a separate primitive of the same mesh primitive, with vertex order kept.
    EXPECT_EQ(s.primitives[1].gltfMesh, 0);
    expectVecNear(s.primitives[1].positions[1], {-1.f, 0.f, 0.f}, 0.f, "mirrored vertex 1");
}

TEST(GltfLoad, IndexTypesAndNonIndexed) {
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    std::vector<uint8_t> i8(q.idx.begin(), q.idx.end());
    std::vector<uint16_t> i16(q.idx.begin(), q.idx.end());
    const int m8 = b.mesh("leaf8", attrs, b.indices(i8), -1);
    const int m16 = b.mesh("leaf16", attrs, b.indices(i16), -1);
    const int m32 = b.mesh("leaf32", attrs, b.indices(q.idx), -1);
    // Non-indexed: 6 vertices written out.
    std::vector<float> flat;
    for (uint32_t i : q.idx) flat.insert(flat.end(), q.positions.begin() + 3 * i, q.positions.begin() + 3 * i + 3);
    const int mflat = b.mesh("leafflat", {{"POSITION", b.floats(flat, "VEC3", 3)}}, -1, -1);
    const int mlines = b.mesh("leaflines", attrs, b.indices(q.idx), -1, 1);  // LINES: skipped with a warning
    for (int m : {m8, m16, m32, mflat, mlines}) b.node({{"mesh", m}, {"translation", {3.0 * m, 0, 0}}}, true);
    const Scene s = loadOk(b.write(tempDir(), "indices.glb", true));
    ASSERT_EQ(s.primitives.size(), 4u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(s.primitives[size_t(i)].indices, q.idx) << s.primitives[size_t(i)].name;
    EXPECT_EQ(s.primitives[3].indices, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(s.leaves.size(), 4u) << "the non-indexed quad welds into one leaf by position";
    bool warned = false;  // in the one "not supported" line
    for (const std::string& w : s.warnings) warned |= w.find("LINES in mesh 'leaflines'") != std::string::npos;
    EXPECT_TRUE(warned);
}

// ---------------------------------------------------------------------------------------------
// materials, textures, attributes
// ---------------------------------------------------------------------------------------------

// The physical leaf's T = t C x colour factor (docs/lighting.md, "The leaf"): the colour factor is read and
// clamped; a malformed one is white with a warning; the extension's textures are named in a warning, not read.
TEST(GltfLoad, DiffuseTransmissionColourFactorAndRefusedTextures) {
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    const int texture = b.embeddedPngTexture(encodePng(1, 1, {255, 255, 255, 255}));
    const int tinted = b.material({{"name", "tinted"},
                                   {"extensions", {{"KHR_materials_diffuse_transmission",
                                                    {{"diffuseTransmissionFactor", 0.5}, {"diffuseTransmissionColorFactor", {0.2, 1.5, -1.0}},
                                                     {"diffuseTransmissionTexture", {{"index", texture}}}}}}}});
    const int malformed = b.material({{"name", "malformed"},
                                      {"extensions", {{"KHR_materials_diffuse_transmission",
                                                       {{"diffuseTransmissionFactor", 0.3}, {"diffuseTransmissionColorFactor", {0.5, 0.5}}}}}}});
    int n = 0;
    for (int m : {tinted, malformed}) b.node({{"mesh", b.mesh("card", attrs, b.indices(q.idx), m)}, {"translation", {2.0 * n++, 0, 0}}}, true);
    b.doc["extensionsUsed"] = {"KHR_materials_diffuse_transmission"};
    const Scene s = loadOk(b.write(tempDir(), "transmission_colour.gltf", false));
    ASSERT_EQ(s.materials.size(), 2u);
    EXPECT_FLOAT_EQ(s.materials[0].transparency, 0.5f);
    EXPECT_EQ(s.materials[0].transmissionColor, glm::vec3(0.2f, 1.f, 0.f)) << "clamped to [0, 1]";
    EXPECT_EQ(s.materials[1].transmissionColor, glm::vec3(1.f)) << "two numbers: white";
    bool textureNamed = false, malformedNamed = false;
    for (const std::string& w : s.warnings) {
        textureNamed |= w.find("'tinted'") != std::string::npos && w.find("diffuseTransmissionTexture is not read") != std::string::npos;
        malformedNamed |= w.find("'malformed'") != std::string::npos && w.find("diffuseTransmissionColorFactor") != std::string::npos;
    }
    EXPECT_TRUE(textureNamed);
    EXPECT_TRUE(malformedNamed);
}

TEST(GltfLoad, MaterialsTransmissionAndSpecularGlossiness) {
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    const int plain = b.material({{"name", "leaf_plain"}, {"alphaMode", "MASK"}, {"alphaCutoff", 0.4}, {"doubleSided", true},
                                  {"pbrMetallicRoughness", {{"baseColorFactor", {0.1, 0.2, 0.3, 0.9}}}}});
    const int trans = b.material({{"name", "leaf_trans"}, {"alphaMode", "BLEND"},
                                  {"extensions", {{"KHR_materials_diffuse_transmission", {{"diffuseTransmissionFactor", 0.6}}}}}});
    const int sg = b.material({{"name", "foliage_sg"},
                               {"extensions", {{"KHR_materials_pbrSpecularGlossiness", {{"diffuseFactor", {0.5, 0.6, 0.7, 1.0}}}}}}});
    const int bark = b.material({{"name", "Bark"}});
    int n = 0;
    for (int m : {plain, trans, sg, bark}) b.node({{"mesh", b.mesh("card", attrs, b.indices(q.idx), m)}, {"translation", {2.0 * n++, 0, 0}}}, true);
    b.doc["extensionsUsed"] = {"KHR_materials_diffuse_transmission", "KHR_materials_pbrSpecularGlossiness"};
    gltf::LoadOptions opt;
    opt.defaultLeafTransparency = 0.25f;
    const Scene s = loadOk(b.write(tempDir(), "materials.gltf", false), opt);
    ASSERT_EQ(s.materials.size(), 4u);
    EXPECT_EQ(s.materials[0].alphaMode, AlphaMode::Mask);
    EXPECT_FLOAT_EQ(s.materials[0].alphaCutoff, 0.4f);
    EXPECT_TRUE(s.materials[0].doubleSided);
    EXPECT_EQ(s.materials[0].baseColor, glm::vec4(0.1f, 0.2f, 0.3f, 0.9f));
    EXPECT_FALSE(s.materials[0].hasTransmission);
    EXPECT_FLOAT_EQ(s.materials[0].transparency, 0.25f);
    EXPECT_EQ(s.materials[1].alphaMode, AlphaMode::Blend);
    EXPECT_TRUE(s.materials[1].hasTransmission);
    EXPECT_FLOAT_EQ(s.materials[1].transparency, 0.6f);
    EXPECT_EQ(s.materials[2].baseColor, glm::vec4(0.5f, 0.6f, 0.7f, 1.f));
    ASSERT_EQ(s.leaves.size(), 3u) << "bark is an occluder";
    EXPECT_FLOAT_EQ(s.leaves[0].transparency, 0.25f);
    EXPECT_FLOAT_EQ(s.leaves[1].transparency, 0.6f);
    EXPECT_EQ(s.primitives[3].surface, SurfaceClass::Occluder);
    // Overrides win over the patterns (exact mesh or material name).
    opt.rules.overrides = {{"Bark", SurfaceClass::Receiver}, {"leaf_trans", SurfaceClass::Occluder}};
    const Scene o = loadOk(tempDir() / "materials.gltf", opt);
    EXPECT_EQ(o.primitives[3].surface, SurfaceClass::Receiver);
    EXPECT_EQ(o.primitives[1].surface, SurfaceClass::Occluder);
    EXPECT_EQ(o.leaves.size(), 2u);
}

TEST(GltfLoad, TexturesDecodedMissingOrBrokenAreWarnings) {
    // 2x2 RGBA with known alpha, referenced three ways: embedded PNG (via the sg diffuseTexture),
    // a missing file, an undecodable file.
    const std::vector<uint8_t> rgba = {255, 0, 0, 0, 0, 255, 0, 255, 0, 0, 255, 128, 9, 9, 9, 64};
    const std::vector<uint8_t> png = encodePng(2, 2, rgba);
    writeFile(tempDir() / "good.png", png.data(), png.size());
    writeFile(tempDir() / "broken.png", "this is not an image");
    fs::remove(tempDir() / "missing.png");
    GltfBuilder b;
    Quad q;
    const json attrs = quadAttributes(b, q);
    b.doc["images"] = {{{"uri", "good.png"}}, {{"uri", "missing.png"}}, {{"uri", "broken.png"}}};
    b.doc["textures"] = {{{"source", 0}}, {{"source", 1}}, {{"source", 2}}};
    const int good = b.material({{"name", "leaf_good"}, {"alphaMode", "MASK"}, {"alphaCutoff", 0.5},
                                 {"extensions", {{"KHR_materials_pbrSpecularGlossiness", {{"diffuseTexture", {{"index", 0}}}}}}}});
    const int missing = b.material({{"name", "leaf_missing"}, {"alphaMode", "MASK"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}}}});
    const int broken = b.material({{"name", "leaf_broken"}, {"alphaMode", "MASK"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 2}}}}}});
    int n = 0;
    for (int m : {good, missing, broken}) b.node({{"mesh", b.mesh("card", attrs, b.indices(q.idx), m)}, {"translation", {2.0 * n++, 0, 0}}}, true);
    const fs::path path = b.write(tempDir(), "textures.gltf", false);
    const Scene s = loadOk(path);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].width, 2u);
    EXPECT_EQ(s.textures[0].rgba, rgba);
    EXPECT_EQ(s.materials[0].baseColorTexture, 0);
    EXPECT_EQ(s.materials[1].baseColorTexture, -1);
    EXPECT_EQ(s.materials[2].baseColorTexture, -1);
    bool warnedMissing = false, warnedBroken = false;
    for (const std::string& w : s.warnings) {
        warnedMissing |= w.find("missing.png") != std::string::npos;
        warnedBroken |= w.find("broken.png") != std::string::npos;
    }
    EXPECT_TRUE(warnedMissing);
    EXPECT_TRUE(warnedBroken);
    // The alpha channel becomes mask layer 0 (resampled to 2x2: identical texels).
    const CanopyGeometry cg = buildCanopyGeometry(s, false, 2);
    ASSERT_EQ(cg.maskLayersCount, 1u);
    EXPECT_EQ(cg.maskAlpha, (std::vector<uint8_t>{0, 255, 128, 64}));
    EXPECT_EQ(cg.maskLayers[0], 0u);
    EXPECT_EQ(cg.maskLayers[4], kNoMask);
    // Without texture loading: no textures, no warnings about them.
    gltf::LoadOptions noTex;
    noTex.loadTextures = false;
    const Scene t = loadOk(path, noTex);
    EXPECT_TRUE(t.textures.empty());
}

TEST(GltfLoad, LeafIdAndBakedAttributes) {
    GltfBuilder b;
    // Two touching quads (would weld into one component) split by _LEAF_ID (unsigned byte).
    std::vector<float> pos{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0, 2, 1, 0};
    std::vector<uint32_t> idx{0, 1, 2, 0, 2, 3, 4, 5, 2, 4, 2, 1};
    std::vector<uint8_t> ids{3, 3, 3, 3, 9, 9};
    std::vector<float> back(18), vis(12), color(18);
    for (size_t i = 0; i < back.size(); ++i) back[i] = 0.01f * float(i), color[i] = 0.5f + 0.02f * float(i);
    for (size_t i = 0; i < vis.size(); ++i) vis[i] = float(100 + i);
    const int idView = b.view(ids.data(), ids.size(), 34962);
    json attrs = {{"POSITION", b.floats(pos, "VEC3", 3)},   {"_LEAF_ID", b.accessor(idView, 5121, 6, "SCALAR")},
                  {"COLOR_0", b.floats(color, "VEC3", 3)},  {"_CANOPY_AO_BACK", b.floats(back, "VEC3", 3)},
                  {"_CANOPY_VISIBILITY", b.floats(vis, "VEC2", 2)}};
    b.node({{"mesh", b.mesh("leaves", attrs, b.indices(idx), -1)}}, true);
    // Vertices 1 and 2 are shared: a triangle takes the id of its first vertex.
    const Scene s = loadOk(b.write(tempDir(), "leafid.glb", true));
    ASSERT_EQ(s.leaves.size(), 2u);
    EXPECT_EQ(s.leaves[0].triangleCount, 2u);
    EXPECT_EQ(s.leaves[1].firstTriangle, 2u);
    const Primitive& p = s.primitives[0];
    ASSERT_EQ(p.ambientBack.size(), 6u);
    ASSERT_EQ(p.ambientFront.size(), 6u) << "COLOR_0 is the front term next to _CANOPY_AO_BACK";
    ASSERT_EQ(p.visibility.size(), 6u);
    for (size_t v = 0; v < 6; ++v) {
        EXPECT_EQ(p.ambientBack[v], glm::vec3(back[3 * v], back[3 * v + 1], back[3 * v + 2]));
        EXPECT_EQ(p.ambientFront[v], glm::vec3(color[3 * v], color[3 * v + 1], color[3 * v + 2]));
        EXPECT_EQ(p.visibility[v], glm::vec2(vis[2 * v], vis[2 * v + 1]));
    }
    EXPECT_TRUE(s.hasBakedAmbient());
}

// ---------------------------------------------------------------------------------------------
// bad input
// ---------------------------------------------------------------------------------------------

TEST(GltfLoad, BadInputsAreErrorsNamingTheFile) {
    expectError(tempDir() / "does_not_exist.gltf", "missing file");
    fs::create_directories(tempDir() / "a_directory.gltf");
    expectError(tempDir() / "a_directory.gltf", "directory");
    writeFile(tempDir() / "empty.gltf", "");
    expectError(tempDir() / "empty.gltf", "empty file");
    writeFile(tempDir() / "invalid.gltf", "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ ");
    expectError(tempDir() / "invalid.gltf", "invalid JSON");
    writeFile(tempDir() / "text.gltf", "hello world");
    expectError(tempDir() / "text.gltf", "not JSON at all");

    auto quadFile = [](const std::string& name, bool glb, auto&& mutate) {
        GltfBuilder b;
        Quad q;
        json attrs = quadAttributes(b, q);
        int indices = b.indices(q.idx);
        b.node({{"mesh", b.mesh("leaf", attrs, indices, -1)}}, true);
        mutate(b);
        return b.write(tempDir(), name, glb);
    };
    // Good control file: loads.
    loadOk(quadFile("control.glb", true, [](GltfBuilder&) {}));

    // GLB truncated in the middle of its BIN chunk.
    {
        const fs::path p = quadFile("truncated.glb", true, [](GltfBuilder&) {});
        std::vector<uint8_t> bytes = readFile(p);
        bytes.resize(bytes.size() - 40);
        writeFile(p, bytes.data(), bytes.size());
        expectError(p, "truncated GLB");
    }
    // GLB whose JSON chunk claims more bytes than the file holds.
    {
        const fs::path p = quadFile("oversized.glb", true, [](GltfBuilder&) {});
        std::vector<uint8_t> bytes = readFile(p);
        const uint32_t huge = 0x7FFFFFF0u;
        std::memcpy(&bytes[12], &huge, 4);
        writeFile(p, bytes.data(), bytes.size());
        expectError(p, "oversized GLB chunk");
    }
    // Accessor past the end of its bufferView.
    expectError(quadFile("accessor_range.gltf", false, [](GltfBuilder& b) { b.doc["accessors"][0]["count"] = 400; }), "accessor out of range");
    expectError(quadFile("accessor_offset.glb", true, [](GltfBuilder& b) { b.doc["accessors"][1]["byteOffset"] = 1000; }), "accessor offset");
    // bufferView past the end of the buffer.
    expectError(quadFile("view_range.gltf", false, [](GltfBuilder& b) { b.doc["bufferViews"][0]["byteLength"] = 100000; }), "bufferView out of range");
    // Index out of range.
    {
        GltfBuilder b;
        Quad q;
        q.idx[4] = 17;
        json attrs = quadAttributes(b, q);
        b.node({{"mesh", b.mesh("leaf", attrs, b.indices(q.idx), -1)}}, true);
        expectError(b.write(tempDir(), "index_range.gltf", false), "index out of range");
    }
    // NaN and Inf positions.
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        GltfBuilder b;
        Quad q;
        q.positions[4] = bad;
        json attrs = quadAttributes(b, q);
        b.doc["accessors"][0].erase("min");
        b.doc["accessors"][0].erase("max");
        b.node({{"mesh", b.mesh("leaf", attrs, b.indices(q.idx), -1)}}, true);
        expectError(b.write(tempDir(), std::isnan(bad) ? "nan.glb" : "inf.glb", true), "non-finite position");
    }
    // Missing POSITION.
    expectError(quadFile("no_position.gltf", false, [](GltfBuilder& b) { b.doc["meshes"][0]["primitives"][0]["attributes"].erase("POSITION"); }),
                "missing POSITION");
    // Missing .bin next to a .gltf.
    {
        const fs::path p = quadFile("no_bin.gltf", false, [](GltfBuilder&) {});
        fs::remove(tempDir() / "no_bin.gltf.bin");
        expectError(p, "missing buffer file");
    }
    // A scene with no foliage is fine.
    {
        GltfBuilder b;
        Quad q;
        json attrs = quadAttributes(b, q);
        b.node({{"mesh", b.mesh("ground", attrs, b.indices(q.idx), -1)}}, true);
        const Scene s = loadOk(b.write(tempDir(), "no_foliage.gltf", false));
        EXPECT_FALSE(s.hasFoliage());
        EXPECT_TRUE(s.hasReceivers());
    }
    // A null output scene is refused too.
    std::string error;
    EXPECT_EQ(gltf::loadScene((tempDir() / "control.glb").string(), {}, nullptr, &error), Result::InvalidArgument);
}


TEST(GltfBirch, LoadsUprightWithLeaves) {
    const Scene s = loadOk(birchPath());
    glm::vec3 lo, hi, flo, fhi;
    s.boundsAll(&lo, &hi);
    s.bounds(SurfaceClass::Foliage, &flo, &fhi);
    std::printf("birch: %zu leaves, %zu primitives, %zu textures, %zu warnings\n", s.leaves.size(), s.primitives.size(),
                s.textures.size(), s.warnings.size());
    std::printf("birch bounds: (%.3f %.3f %.3f) - (%.3f %.3f %.3f); foliage (%.3f %.3f %.3f) - (%.3f %.3f %.3f)\n", lo.x, lo.y, lo.z,
                hi.x, hi.y, hi.z, flo.x, flo.y, flo.z, fhi.x, fhi.y, fhi.z);
    for (const std::string& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
    EXPECT_GT(s.leaves.size(), 5000u);
    EXPECT_LT(s.leaves.size(), 8000u);
    const glm::vec3 size = hi - lo;
    // Upright along +Y: the tree is much taller than wide and stands near y = 0.
    EXPECT_GT(size.y, 1.3f * std::max(size.x, size.z));  // 7.5 m tall, 5.2 m wide (Z-up root applied)
    EXPECT_GT(size.y, 2.f);   // metres, a real tree
    EXPECT_LT(size.y, 40.f);
    EXPECT_LT(std::fabs(lo.y), 0.1f * size.y);
    EXPECT_GT(flo.y, lo.y + 0.2f * size.y) << "the crown is above the trunk's foot";
    ASSERT_EQ(s.textures.size(), 1u) << "leaf texture decoded, bark texture missing";
    EXPECT_FALSE(s.warnings.empty()) << "the missing bark texture is reported";
    // BLEND leaves with an alpha texture produce a mask layer.
    const CanopyGeometry cg = buildCanopyGeometry(s, true, 64);
    EXPECT_EQ(cg.maskLayersCount, 1u);
    EXPECT_EQ(cg.leafCount, s.leaves.size());
}
