// canopy::gltf classification: what the file says decides foliage, occluder and receiver, with no
// flags (issue 12); overrides win and a refusal names what it saw.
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
