// canopy::gltf: files built by hand in the test (JSON + binary written here, independent of the
// loader) are loaded and checked against analytic values: node hierarchies, index types,
// materials and extensions, textures, bad inputs, the birch asset, and the save -> load round trip.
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

using namespace canopy;
using namespace canopy::scene;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() { return canopy::test::processTempDir(); }

void writeFile(const fs::path& path, const void* data, size_t size) { canopy::test::writeBytes(path, data, size); }
void writeFile(const fs::path& path, const std::string& s) { writeFile(path, s.data(), s.size()); }
std::vector<uint8_t> readFile(const fs::path& path) { return canopy::test::readBytes(path); }

using canopy::test::encodePng;
using canopy::test::GltfBuilder;

// Unit quad in the XY plane (normal +Z), 4 vertices, with uvs.
struct Quad {
    std::vector<float> positions{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    std::vector<float> normals{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    std::vector<float> uvs{0, 1, 1, 1, 1, 0, 0, 0};
    std::vector<uint32_t> idx{0, 1, 2, 0, 2, 3};
};

json quadAttributes(GltfBuilder& b, const Quad& q) {
    return {{"POSITION", b.floats(q.positions, "VEC3", 3)}, {"NORMAL", b.floats(q.normals, "VEC3", 3)},
            {"TEXCOORD_0", b.floats(q.uvs, "VEC2", 2)}};
}

Scene loadOk(const fs::path& path, const gltf::LoadOptions& options = {}) {
    Scene s;
    std::string error;
    const Result r = gltf::loadScene(path.string(), options, &s, &error);
    EXPECT_EQ(r, Result::Success) << error;
    return s;
}

void expectError(const fs::path& path, const char* what) {
    Scene s;
    std::string error;
    const Result r = gltf::loadScene(path.string(), {}, &s, &error);
    EXPECT_EQ(r, Result::InvalidArgument) << what;
    EXPECT_NE(error.find(path.string()), std::string::npos) << what << ": error does not name the file: " << error;
    EXPECT_FALSE(error.empty());
    std::printf("  [%s] %s\n", what, error.c_str());
}

void expectVecNear(glm::vec3 a, glm::vec3 b, float eps, const char* what) {
    EXPECT_NEAR(a.x, b.x, eps) << what;
    EXPECT_NEAR(a.y, b.y, eps) << what;
    EXPECT_NEAR(a.z, b.z, eps) << what;
}

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// the birch (Sketchfab "Tree Bake Upload" by restlessmonkey, CC-BY-4.0)
// ---------------------------------------------------------------------------------------------

fs::path birchPath() {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return fs::path(dir ? dir : "ctest/data") / "birch" / "scene.gltf";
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
// classification: what the file says, with no flags (issue 12)
// ---------------------------------------------------------------------------------------------

namespace {

// name hints off: only what the file says decides
gltf::LoadOptions withoutNameHints() {
    gltf::LoadOptions o;
    o.rules.foliage.clear();
    o.rules.occluder.clear();
    o.rules.receiver.clear();
    return o;
}

// Every primitive whose mesh name starts with a key has that class; prints the table.
void expectClasses(const Scene& s, const std::vector<std::pair<std::string, SurfaceClass>>& expected, const std::string& what) {
    std::printf("%s:\n%s", what.c_str(), formatClassificationTable(s, "  ").c_str());
    for (const auto& [mesh, surface] : expected) {
        bool seen = false;
        for (const Primitive& p : s.primitives)
            if (p.name.rfind(mesh, 0) == 0) {
                seen = true;
                EXPECT_EQ(p.surface, surface) << what << ": " << p.name << " (" << p.classReason << ")";
                EXPECT_FALSE(p.classReason.empty()) << what << ": " << p.name;
            }
        EXPECT_TRUE(seen) << what << ": no mesh " << mesh;
    }
}

fs::path quaterniusPath() {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return fs::path(dir ? dir : "ctest/data") / "quaternius-commontree1" / "CommonTree_1.gltf";
}

}  // namespace

TEST(GltfClassify, BirchNeedsNoFlags) {
    for (bool textures : {true, false}) {
        gltf::LoadOptions o = withoutNameHints();
        o.loadTextures = textures;
        const Scene s = loadOk(birchPath(), o);
        // meshname.019_0 is the bark (material "Material.002"), meshname.020_0 the leaves.
        expectClasses(s, {{"meshname.019_0", SurfaceClass::Occluder}, {"meshname.020_0", SurfaceClass::Foliage}},
                      textures ? "birch" : "birch, textures not decoded");
        const Primitive& leaves = s.primitives[1];
        EXPECT_NE(leaves.classReason.find(textures ? "alpha BLEND" : "disconnected"), std::string::npos) << leaves.classReason;
    }
}

TEST(GltfClassify, QuaterniusNeedsNoFlags) {
    // Both materials are alpha MASK and double-sided: the bark's alpha cuts nothing where its uvs fall.
    for (bool textures : {true, false}) {
        gltf::LoadOptions o = withoutNameHints();
        o.loadTextures = textures;
        const Scene s = loadOk(quaterniusPath(), o);
        ASSERT_EQ(s.primitives.size(), 2u);
        EXPECT_EQ(s.primitives[0].surface, SurfaceClass::Occluder) << s.primitives[0].classReason;
        EXPECT_EQ(s.primitives[1].surface, SurfaceClass::Foliage) << s.primitives[1].classReason;
        std::printf("quaternius (textures %d):\n%s", int(textures), formatClassificationTable(s, "  ").c_str());
        EXPECT_EQ(s.leaves.size(), 960u) << "one leaf per card";
    }
    // Its metadata: a normal texture named (missing from the snapshot: a warning), metallic factor 0.
    const Scene s = loadOk(quaterniusPath());
    EXPECT_EQ(s.materials[0].metallic, 0.f);
    EXPECT_EQ(s.materials[0].normalTexture, -1);
    bool warned = false;
    for (const std::string& w : s.warnings) warned |= w.find("normal texture") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(GltfClassify, ProceduralTreeWrittenAsGltf) {
    for (bool glb : {false, true}) {
        const fs::path path = canopy::test::writeProceduralTreeAsGltf(tempDir(), glb ? "procedural.glb" : "procedural.gltf", glb);
        const Scene s = loadOk(path, withoutNameHints());
        expectClasses(s, {{"Object_0", SurfaceClass::Occluder}, {"Object_1", SurfaceClass::Foliage}, {"Object_2", SurfaceClass::Receiver}},
                      "procedural tree as glTF");
        EXPECT_EQ(s.leaves.size(), 600u);
    }
}

TEST(GltfClassify, MadeUpAssetsWithMeaninglessNames) {
    using canopy::test::FoliageEvidence;
    struct Variant {
        FoliageEvidence evidence;
        bool terrain;
        const char* name;
        const char* leafReason;
        const char* groundReason;
    };
    const Variant variants[] = {
        {FoliageEvidence::AlphaTexture, false, "alpha", "alpha MASK", "flat surface below"},
        {FoliageEvidence::CardGeometry, false, "cards", "disconnected", "flat surface below"},
        {FoliageEvidence::DiffuseTransmission, false, "transmission", "KHR_materials_diffuse_transmission", "flat surface below"},
        {FoliageEvidence::CardGeometry, true, "terrain", "disconnected", "much wider than the foliage"},
    };
    for (const Variant& v : variants)
        for (bool glb : {false, true}) {
            const std::string file = std::string("madeup_") + v.name + (glb ? ".glb" : ".gltf");
            // The default name hints are on: "Object_3" / "Material.001" match none of them.
            const Scene s = loadOk(canopy::test::writeMadeUpTree(tempDir(), file, v.evidence, glb, v.terrain));
            expectClasses(s,
                          {{"Object_0", SurfaceClass::Foliage},
                           {"Object_1", SurfaceClass::Occluder},
                           {"Object_2", SurfaceClass::Receiver},
                           {"Object_3", SurfaceClass::Receiver}},
                          file);
            ASSERT_EQ(s.primitives.size(), 4u);
            EXPECT_NE(s.primitives[0].classReason.find(v.leafReason), std::string::npos) << s.primitives[0].classReason;
            EXPECT_NE(s.primitives[1].classReason.find("closed mesh touching the foliage"), std::string::npos) << s.primitives[1].classReason;
            EXPECT_NE(s.primitives[2].classReason.find(v.groundReason), std::string::npos) << s.primitives[2].classReason;
            EXPECT_TRUE(s.hasFoliage());
        }
}

TEST(GltfClassify, OverridesWinAndTheRefusalNamesWhatItSaw) {
    // Opaque single-part meshes with meaningless names: nothing says foliage.
    GltfBuilder b;
    const canopy::test::MeshData blob = canopy::test::closedSphere({0, 4, 0}, {2, 1.5f, 2}, 8, 12);
    const canopy::test::MeshData stem = canopy::test::closedCylinder({0, 0, 0}, 3.f, 0.2f, 10);
    b.node({{"mesh", b.mesh("Object_7", blob.attributes(b), b.indices(blob.indices), b.material({{"name", "Material.001"}}))}}, true);
    b.node({{"mesh", b.mesh("Object_8", stem.attributes(b), b.indices(stem.indices), b.material({{"name", "Material.002"}}))}}, true);
    const fs::path path = b.write(tempDir(), "no_evidence.gltf", false);
    const Scene s = loadOk(path);
    EXPECT_FALSE(s.hasFoliage());
    const std::string message = noFoliageMessage(s);
    std::printf("refusal: %s\n", message.c_str());
    for (const char* name : {"Object_7", "Object_8", "Material.001", "Material.002", "--foliage"})
        EXPECT_NE(message.find(name), std::string::npos) << name << " missing from: " << message;
    // The override the message suggests fixes it; the rest follows from it.
    gltf::LoadOptions o;
    o.rules.addOverrides({"object_7"}, {}, {});
    const Scene f = loadOk(path, o);
    expectClasses(f, {{"Object_7", SurfaceClass::Foliage}, {"Object_8", SurfaceClass::Occluder}}, "with --foliage object_7");
    EXPECT_EQ(f.primitives[0].classReason, "override --foliage object_7");
    // Overrides win over what the file says, receiver first.
    gltf::LoadOptions r;
    r.rules.addOverrides({"Material.002"}, {}, {"Material.002"});
    const Scene g = loadOk(path, r);
    EXPECT_EQ(g.primitives[1].surface, SurfaceClass::Receiver);
    EXPECT_EQ(g.primitives[1].classReason, "override --receiver Material.002");
}

TEST(GltfClassify, InstancesShareOneClassAndOneRow) {
    GltfBuilder b;
    const canopy::test::MeshData cards = canopy::test::leafCards(40, {0, 4, 0}, {2, 1.5f, 2}, 0.3f, 3);
    const int mesh = b.mesh("Object_1", cards.attributes(b), b.indices(cards.indices), b.material({{"name", "Material.005"}}));
    for (int i = 0; i < 3; ++i) b.node({{"mesh", mesh}, {"translation", {10.0 * i, 0, 0}}}, true);
    const Scene s = loadOk(b.write(tempDir(), "three_instances.glb", true));
    ASSERT_EQ(s.primitives.size(), 3u);
    for (const Primitive& p : s.primitives) EXPECT_EQ(p.surface, SurfaceClass::Foliage) << p.classReason;
    const std::vector<ClassificationRow> rows = classificationTable(s);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0].instances, 3u);
    EXPECT_EQ(rows[0].triangles, 80u);
    EXPECT_EQ(rows[0].material, "Material.005");
    const std::string table = formatClassificationTable(s, "> ");
    EXPECT_NE(table.find("> mesh"), std::string::npos) << table;
    EXPECT_NE(table.find("foliage"), std::string::npos) << table;
}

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
