// Hostile input (issue 6): malformed glTF/GLB/EXR files built here byte by byte, and bad
// GeometryDesc handed to createBake / createLightPass. Every case must come back as an error that
// names the file (or the argument) and the problem -- no crash, no hang (each load runs under a
// 20 s watchdog), no NaN in a message.
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/single_tree.h>
#include <canopy/exr.h>
#include <canopy/gltf.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <thread>

#include "exr_header_builder.h"
#include "gltf_test_assets.h"
#include "test_host.h"

using namespace canopy;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() { return canopy::test::processTempDir(); }

void writeFile(const fs::path& path, const void* data, size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), std::streamsize(size));
}
void writeFile(const fs::path& path, const std::vector<uint8_t>& b) { writeFile(path, b.data(), b.size()); }
void writeFile(const fs::path& path, const std::string& s) { writeFile(path, s.data(), s.size()); }
std::vector<uint8_t> readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `work` on a thread; a hang fails the test and ends the process (a stuck thread cannot be
// cancelled), so ctest reports it at once instead of at the process timeout.
template <typename Work>
auto withWatchdog(const std::string& what, Work work) -> decltype(work()) {
    auto future = std::async(std::launch::async, work);
    if (future.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
        std::fprintf(stderr, "HANG: %s did not return within 20 s\n", what.c_str());
        std::fflush(stderr);
        std::_Exit(3);
    }
    return future.get();
}

// True when a message prints a NaN or infinity ("nan", "inf"); the phrase "NaN/Inf" is allowed.
bool mentionsNan(const std::string& s) {
    std::string lower;
    for (char c : s) lower.push_back(char(std::tolower(static_cast<unsigned char>(c))));
    for (const char* word : {"nan", "inf"})
        for (size_t at = lower.find(word); at != std::string::npos; at = lower.find(word, at + 1))
            if (lower.compare(at, 7, "nan/inf") != 0 && lower.compare(at > 4 ? at - 4 : 0, 7, "nan/inf") != 0 &&
                lower.compare(at, 4, "info") != 0)
                return true;
    return false;
}

// loadScene must fail with "<path>: ..." containing `problem` (case-sensitive fragment).
void expectGltfError(const fs::path& path, const std::string& problem) {
    SCOPED_TRACE(path.string());
    scene::Scene s;
    std::string error;
    const Result r = withWatchdog("loadScene(" + path.string() + ")", [&] { return gltf::loadScene(path.string(), {}, &s, &error); });
    EXPECT_EQ(r, Result::InvalidArgument) << error;
    EXPECT_EQ(error.rfind(path.string() + ": ", 0), 0u) << "message does not start with the path: " << error;
    EXPECT_NE(error.find(problem), std::string::npos) << "expected '" << problem << "' in: " << error;
    EXPECT_FALSE(mentionsNan(error)) << error;
}

void expectExrError(const fs::path& path, const std::string& problem) {
    SCOPED_TRACE(path.string());
    uint32_t w = 0, h = 0;
    std::vector<float> rgba;
    std::string error;
    const Result r = withWatchdog("readExr(" + path.string() + ")", [&] { return exr::readExr(path.string(), &w, &h, &rgba, &error); });
    EXPECT_EQ(r, Result::InvalidArgument) << error;
    EXPECT_EQ(error.rfind(path.string() + ": ", 0), 0u) << "message does not start with the path: " << error;
    EXPECT_NE(error.find(problem), std::string::npos) << "expected '" << problem << "' in: " << error;
    EXPECT_TRUE(rgba.empty());
}

// ---- a minimal glTF writer, independent of the loader ----
struct Doc {
    json doc = {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", json::array({json{{"nodes", json::array({0})}}})},
                {"nodes", json::array({json{{"mesh", 0}}})}, {"accessors", json::array()}, {"bufferViews", json::array()}};
    std::vector<uint8_t> bin;

    int view(const void* data, size_t size) {
        while (bin.size() % 4) bin.push_back(0);
        doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}});
        const auto* b = static_cast<const uint8_t*>(data);
        bin.insert(bin.end(), b, b + size);
        return int(doc["bufferViews"].size() - 1);
    }
    int accessor(json a) {
        doc["accessors"].push_back(std::move(a));
        return int(doc["accessors"].size() - 1);
    }
    int positions(const std::vector<float>& p) {
        return accessor({{"bufferView", view(p.data(), p.size() * 4)}, {"componentType", 5126}, {"count", p.size() / 3}, {"type", "VEC3"}});
    }
    int indices(const std::vector<uint32_t>& i) {
        return accessor({{"bufferView", view(i.data(), i.size() * 4)}, {"componentType", 5125}, {"count", i.size()}, {"type", "SCALAR"}});
    }
    void mesh(json attributes, int indicesAccessor = -1) {
        json prim = {{"attributes", std::move(attributes)}};
        if (indicesAccessor >= 0) prim["indices"] = indicesAccessor;
        doc["meshes"] = json::array({json{{"name", "leaves"}, {"primitives", json::array({prim})}}});
    }
    std::vector<uint8_t> glb() const { return canopy::test::glbBytes(doc, bin); }
    fs::path write(const std::string& name) const {
        const fs::path path = tempDir() / name;
        writeFile(path, glb());
        return path;
    }
};

const std::vector<float> kTriangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};

Doc validTriangle() {
    Doc d;
    const int p = d.positions(kTriangle);
    d.mesh({{"POSITION", p}}, d.indices({0, 1, 2}));
    return d;
}

void putU32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
    // at(), not []: a patch past the file's end is a broken test, and GCC 12 at -O3 warned
    // -Wstringop-overflow on the unchecked write into a copy whose size it could not bound.
    for (int k = 0; k < 4; ++k) b.at(at + size_t(k)) = uint8_t(v >> (8 * k));
}

}  // namespace

// The control: the builder's valid file loads, so every failure below is caused by its one defect.
TEST(HostileGltf, ValidControlLoads) {
    scene::Scene s;
    std::string error;
    ASSERT_EQ(gltf::loadScene(validTriangle().write("valid.glb").string(), {}, &s, &error), Result::Success) << error;
    ASSERT_EQ(s.primitives.size(), 1u);
    EXPECT_EQ(s.primitives[0].positions.size(), 3u);
}

TEST(HostileGltf, NonFinitePositions) {
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                      -std::numeric_limits<float>::infinity()}) {
        std::vector<float> p = kTriangle;
        p[4] = bad;
        Doc d;
        const int a = d.positions(p);
        d.mesh({{"POSITION", a}}, d.indices({0, 1, 2}));
        expectGltfError(d.write("nonfinite.glb"), "vertex 1 has a non-finite (NaN/Inf) position");
    }
}

TEST(HostileGltf, IndexOutOfRange) {
    Doc d;
    const int p = d.positions(kTriangle);
    d.mesh({{"POSITION", p}}, d.indices({0, 1, 3}));
    expectGltfError(d.write("index_range.glb"), "index 3 at position 2 is out of range (3 vertices)");
    Doc big;
    const int q = big.positions(kTriangle);
    big.mesh({{"POSITION", q}}, big.indices({0, 0xFFFFFFFFu, 2}));
    expectGltfError(big.write("index_max.glb"), "is out of range");
}

TEST(HostileGltf, AccessorBeyondItsBuffer) {
    Doc d = validTriangle();
    d.doc["accessors"][0]["count"] = 4;  // 48 bytes from a 36-byte view
    expectGltfError(d.write("accessor_past_view.glb"), "run past the end of bufferView");
    Doc o = validTriangle();
    o.doc["accessors"][0]["byteOffset"] = 4;
    expectGltfError(o.write("accessor_offset.glb"), "run past the end of bufferView");
    Doc v = validTriangle();
    v.doc["bufferViews"][0]["byteLength"] = 4096;  // the view claims more than the buffer holds
    expectGltfError(v.write("view_past_buffer.glb"), "lies outside buffer 0");
    Doc s = validTriangle();
    s.doc["bufferViews"][0]["byteStride"] = 200;  // three elements 200 bytes apart
    expectGltfError(s.write("stride_past_view.glb"), "run past the end of bufferView");
    Doc n = validTriangle();
    n.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 77;
    expectGltfError(n.write("accessor_missing.glb"), "meshes[0].primitives[0].attributes.POSITION: 77 is out of range (2 accessors)");
}

// Issue 12: every index in the file is range-checked, with the JSON path and the bad value in the
// message, whether or not the loader would use the object it points at.
TEST(HostileGltf, EveryIndexIsRangeChecked) {
    struct Case {
        const char* name;
        void (*mutate)(json& doc);
        const char* problem;
    };
    const Case cases[] = {
        {"material", [](json& d) { d["meshes"][0]["primitives"][0]["material"] = 99; },
         "meshes[0].primitives[0].material: 99 is out of range (0 materials)"},
        {"material_of_three",
         [](json& d) {
             d["materials"] = json::array({json::object(), json::object(), json::object()});
             d["meshes"][0]["primitives"][0]["material"] = 99;
         },
         "meshes[0].primitives[0].material: 99 is out of range (3 materials)"},
        {"negative_material", [](json& d) { d["meshes"][0]["primitives"][0]["material"] = -4; },
         "meshes[0].primitives[0].material: -4 is not a valid index"},
        {"fractional_indices", [](json& d) { d["meshes"][0]["primitives"][0]["indices"] = 1.5; },
         "meshes[0].primitives[0].indices: 1.5 is not a valid index"},
        {"indices", [](json& d) { d["meshes"][0]["primitives"][0]["indices"] = 5; },
         "meshes[0].primitives[0].indices: 5 is out of range (2 accessors)"},
        {"node_mesh", [](json& d) { d["nodes"][0]["mesh"] = 3; }, "nodes[0].mesh: 3 is out of range (1 meshes)"},
        {"node_child", [](json& d) { d["nodes"][0]["children"] = {7}; }, "nodes[0].children[0]: 7 is out of range (1 nodes)"},
        {"scene_node", [](json& d) { d["scenes"][0]["nodes"] = {0, 2}; }, "scenes[0].nodes[1]: 2 is out of range (1 nodes)"},
        {"default_scene", [](json& d) { d["scene"] = 4; }, "scene: 4 is out of range (1 scenes)"},
        {"base_colour_texture",
         [](json& d) {
             d["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 2}}}}}}};
             d["meshes"][0]["primitives"][0]["material"] = 0;
         },
         "materials[0].pbrMetallicRoughness.baseColorTexture.index: 2 is out of range (0 textures)"},
        {"normal_texture", [](json& d) { d["materials"] = {{{"normalTexture", {{"index", 0}}}}}; },
         "materials[0].normalTexture.index: 0 is out of range (0 textures)"},
        {"extension_texture",
         [](json& d) {
             d["materials"] = {{{"extensions", {{"KHR_materials_pbrSpecularGlossiness", {{"diffuseTexture", {{"index", 6}}}}}}}}};
         },
         "materials[0].extensions.KHR_materials_pbrSpecularGlossiness.diffuseTexture.index: 6 is out of range (0 textures)"},
        {"texture_source",
         [](json& d) {
             d["textures"] = {{{"source", 1}}};
         },
         "textures[0].source: 1 is out of range (0 images)"},
        {"texture_sampler",
         [](json& d) {
             d["textures"] = {{{"sampler", 3}}};
         },
         "textures[0].sampler: 3 is out of range (0 samplers)"},
        {"image_view", [](json& d) { d["images"] = {{{"bufferView", 9}, {"mimeType", "image/png"}}}; },
         "images[0].bufferView: 9 is out of range (2 bufferViews)"},
        {"accessor_view", [](json& d) { d["accessors"][1]["bufferView"] = 8; }, "accessors[1].bufferView: 8 is out of range (2 bufferViews)"},
        {"view_buffer", [](json& d) { d["bufferViews"][1]["buffer"] = 1; }, "bufferViews[1].buffer: 1 is out of range (1 buffers)"},
        {"skin_joint", [](json& d) { d["skins"] = {{{"joints", {0, 5}}}}; }, "skins[0].joints[1]: 5 is out of range (1 nodes)"},
        {"animation_sampler",
         [](json& d) { d["animations"] = {{{"channels", {{{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}}}}, {"samplers", json::array()}}}; },
         "animations[0].channels[0].sampler: 1 is out of range (0 animation samplers)"},
        {"instancing_accessor",
         [](json& d) { d["nodes"][0]["extensions"] = {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 12}}}}}}; },
         "nodes[0].extensions.EXT_mesh_gpu_instancing.attributes.TRANSLATION: 12 is out of range (2 accessors)"},
    };
    for (const Case& c : cases) {
        Doc d = validTriangle();
        c.mutate(d.doc);
        expectGltfError(d.write(std::string("index_") + c.name + ".glb"), c.problem);
    }
}

TEST(HostileGltf, UnsupportedRequiredExtensionIsRefused) {
    Doc d = validTriangle();
    d.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    d.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    expectGltfError(d.write("draco_required.glb"), "extensionsRequired names KHR_draco_mesh_compression, which Canopy does not read");
}

TEST(HostileGltf, AbsurdDeclaredCounts) {
    // 2^31 elements without a bufferView (zeros by the spec): would be 24 GiB of positions.
    Doc z;
    z.positions(kTriangle);  // a non-empty BIN chunk; the POSITION accessor below does not use it
    const int zeros = z.accessor({{"componentType", 5126}, {"count", 1u << 31}, {"type", "VEC3"}});
    z.mesh({{"POSITION", zeros}});
    expectGltfError(z.write("count_2_31_zeros.glb"), "count 2147483648 exceeds the limit");
    // 2^31 elements in a 36-byte view.
    Doc v = validTriangle();
    v.doc["accessors"][0]["count"] = 1u << 31;
    expectGltfError(v.write("count_2_31_view.glb"), "2147483648");
    // 2^32 - 1 indices.
    Doc i = validTriangle();
    i.doc["accessors"][1]["count"] = 0xFFFFFFFFu;
    expectGltfError(i.write("count_indices.glb"), "4294967295");
}

TEST(HostileGltf, MissingPosition) {
    Doc d = validTriangle();
    d.doc["meshes"][0]["primitives"][0]["attributes"] = {{"NORMAL", 0}};
    expectGltfError(d.write("no_position.glb"), "missing POSITION");
}

TEST(HostileGltf, TruncatedAndOversizedGlbChunks) {
    const std::vector<uint8_t> good = validTriangle().glb();
    // Cut in the middle of the BIN chunk: the header's length no longer matches.
    std::vector<uint8_t> cut(good.begin(), good.begin() + long(good.size() - 10));
    writeFile(tempDir() / "truncated.glb", cut);
    expectGltfError(tempDir() / "truncated.glb", "truncated GLB");
    // Only the 12-byte header.
    std::vector<uint8_t> header(good.begin(), good.begin() + 12);
    writeFile(tempDir() / "header_only.glb", header);
    expectGltfError(tempDir() / "header_only.glb", "truncated GLB");
    // JSON chunk length larger than the file.
    std::vector<uint8_t> json = good;
    putU32(json, 12, 0x7FFFFFF0u);
    writeFile(tempDir() / "json_chunk_oversized.glb", json);
    expectGltfError(tempDir() / "json_chunk_oversized.glb", "JSON chunk of 2147483632 bytes runs past the end");
    // BIN chunk length larger than the file (the header length kept consistent with the file).
    std::vector<uint8_t> bin = good;
    const uint32_t jsonLength = uint32_t(bin[12]) | uint32_t(bin[13]) << 8 | uint32_t(bin[14]) << 16 | uint32_t(bin[15]) << 24;
    putU32(bin, 20 + jsonLength, 0xFFFFFFF0u);
    writeFile(tempDir() / "bin_chunk_oversized.glb", bin);
    expectGltfError(tempDir() / "bin_chunk_oversized.glb", "BIN chunk of 4294967280 bytes runs past the end");
    // Header length beyond the file, and a wrong version.
    std::vector<uint8_t> length = good;
    putU32(length, 8, uint32_t(good.size() + 1000));
    writeFile(tempDir() / "length_oversized.glb", length);
    expectGltfError(tempDir() / "length_oversized.glb", "truncated GLB: header says");
    std::vector<uint8_t> version = good;
    putU32(version, 4, 1);
    writeFile(tempDir() / "version1.glb", version);
    expectGltfError(tempDir() / "version1.glb", "GLB version 1 is not supported");
}

TEST(HostileGltf, InvalidJson) {
    writeFile(tempDir() / "broken.gltf", std::string(R"({"asset": {"version": "2.0"}, "meshes": [ )"));
    expectGltfError(tempDir() / "broken.gltf", "invalid glTF");
    writeFile(tempDir() / "not_json.gltf", std::string("this is not json at all"));
    expectGltfError(tempDir() / "not_json.gltf", "not a glTF file");
    writeFile(tempDir() / "binary.gltf", std::vector<uint8_t>{0x00, 0xFF, 0x13, 0x37, 0x42});
    expectGltfError(tempDir() / "binary.gltf", "not a glTF file");
    // Wrong types where numbers are expected.
    writeFile(tempDir() / "wrong_types.gltf",
              std::string(R"({"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":"three","type":"VEC3"}],)"
                          R"("nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})"));
    expectGltfError(tempDir() / "wrong_types.gltf", "invalid glTF: 'count' property");
    // Deep nesting inside extras (tinygltf parses those recursively).
    std::string deep = R"({"asset":{"version":"2.0"},"extras":)" + std::string(100000, '[') + std::string(100000, ']') + "}";
    writeFile(tempDir() / "deep.gltf", deep);
    expectGltfError(tempDir() / "deep.gltf", "nested deeper than");
}

TEST(HostileGltf, NodeGraphBombsAreRefused) {
    // 40 levels, each node naming the next one twice: 2^40 instances of one mesh.
    Doc bomb = validTriangle();
    bomb.doc["nodes"] = json::array();
    for (int n = 0; n < 40; ++n) bomb.doc["nodes"].push_back({{"mesh", 0}, {"children", json::array({n + 1, n + 1})}});
    bomb.doc["nodes"].push_back({{"mesh", 0}});
    expectGltfError(bomb.write("node_bomb.glb"), "mesh instances");
    // A chain 5000 deep (the walk recurses).
    Doc chain = validTriangle();
    chain.doc["nodes"] = json::array();
    for (int n = 0; n < 5000; ++n) chain.doc["nodes"].push_back({{"children", json::array({n + 1})}});
    chain.doc["nodes"].push_back({{"mesh", 0}});
    expectGltfError(chain.write("node_chain.glb"), "node hierarchy deeper than");
    // A cycle.
    Doc cycle = validTriangle();
    cycle.doc["nodes"] = json::array({json{{"mesh", 0}, {"children", {1}}}, json{{"children", {0}}}});
    expectGltfError(cycle.write("node_cycle.glb"), "cycle in the node hierarchy");
}

TEST(HostileGltf, UnreadableDirectoryEmptyAndSpecialPaths) {
    expectGltfError(tempDir() / "does_not_exist.glb", "file not found");
    writeFile(tempDir() / "plain_file", std::string("x"));
    expectGltfError(tempDir() / "plain_file" / "child.glb", "file not found");  // ENOTDIR
    fs::create_directories(tempDir() / "a_directory.glb");
    expectGltfError(tempDir() / "a_directory.glb", "is a directory");
    writeFile(tempDir() / "empty.glb", std::string());
    expectGltfError(tempDir() / "empty.glb", "file is empty");
    // A FIFO nobody writes to: opening it would block forever.
    const fs::path fifo = tempDir() / "fifo.gltf";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    expectGltfError(fifo, "not a regular file");
    expectGltfError("/dev/zero", "not a regular file");
    if (::geteuid() != 0) {  // root reads mode-000 files anyway
        const fs::path locked = validTriangle().write("locked.glb");
        fs::permissions(locked, fs::perms::none);
        expectGltfError(locked, "cannot open");
    }
}

TEST(HostileGltf, ExternalUrisToSpecialFilesDoNotHang) {
    Doc d = validTriangle();
    json doc = d.doc;
    doc["buffers"] = json::array({json{{"byteLength", 64}, {"uri", "/dev/zero"}}});
    writeFile(tempDir() / "uri_dev_zero.gltf", doc.dump());
    expectGltfError(tempDir() / "uri_dev_zero.gltf", "invalid glTF");
    doc["buffers"] = json::array({json{{"byteLength", 64}, {"uri", "fifo_uri"}}});
    ASSERT_EQ(::mkfifo((tempDir() / "fifo_uri").c_str(), 0600), 0);
    writeFile(tempDir() / "uri_fifo.gltf", doc.dump());
    expectGltfError(tempDir() / "uri_fifo.gltf", "invalid glTF");
}

TEST(HostileGltf, MemoryEntryPointNamesItsInput) {
    const std::vector<uint8_t> good = validTriangle().glb();
    scene::Scene s;
    std::string error;
    ASSERT_EQ(gltf::loadSceneFromMemory(good.data(), good.size(), "mem.glb", {}, &s, &error), Result::Success) << error;
    EXPECT_EQ(s.primitives.size(), 1u);
    std::vector<uint8_t> cut(good.begin(), good.begin() + 30);
    EXPECT_EQ(gltf::loadSceneFromMemory(cut.data(), cut.size(), "mem.glb", {}, &s, &error), Result::InvalidArgument);
    EXPECT_EQ(error.rfind("mem.glb: truncated GLB", 0), 0u) << error;
    EXPECT_EQ(gltf::loadSceneFromMemory(nullptr, 0, "nothing", {}, &s, &error), Result::InvalidArgument);
    EXPECT_EQ(error.rfind("nothing: ", 0), 0u) << error;
}

// ---- EXR ----
namespace {
fs::path writeValidExr(const std::string& name, uint32_t w, uint32_t h) {
    std::vector<float> rgba(size_t(w) * h * 4, 0.5f);
    const fs::path path = tempDir() / name;
    std::string error;
    EXPECT_EQ(exr::writeExr(path.string(), w, h, 4, rgba.data(), nullptr, &error), Result::Success) << error;
    return path;
}
}  // namespace

TEST(HostileExr, NonExrFilesAreRefused) {
    const fs::path glb = validTriangle().write("model_not_exr.exr");
    expectExrError(glb, "not an OpenEXR file");
    writeFile(tempDir() / "text.exr", std::string("hello, this is text"));
    expectExrError(tempDir() / "text.exr", "not an OpenEXR file");
    writeFile(tempDir() / "empty.exr", std::string());
    expectExrError(tempDir() / "empty.exr", "too short");
    writeFile(tempDir() / "magic_only.exr", std::vector<uint8_t>{0x76, 0x2f, 0x31, 0x01});
    expectExrError(tempDir() / "magic_only.exr", "EXR");
}

TEST(HostileExr, PathsThatAreNotFiles) {
    expectExrError(tempDir() / "missing.exr", "file not found");
    fs::create_directories(tempDir() / "dir.exr");
    expectExrError(tempDir() / "dir.exr", "is a directory");
    const fs::path fifo = tempDir() / "fifo.exr";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    expectExrError(fifo, "not a regular file");
    expectExrError("/dev/zero", "not a regular file");
}

TEST(HostileExr, TruncatedAndCorrupted) {
    const fs::path good = writeValidExr("good.exr", 64, 64);
    {
        uint32_t w, h;
        std::vector<float> rgba;
        std::string error;
        ASSERT_EQ(exr::readExr(good.string(), &w, &h, &rgba, &error), Result::Success) << error;  // the control
    }
    const std::vector<uint8_t> bytes = readFile(good);
    for (size_t keep : {size_t(8), size_t(40), bytes.size() / 2, bytes.size() - 1}) {
        std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(keep));
        const fs::path path = tempDir() / ("cut_" + std::to_string(keep) + ".exr");
        writeFile(path, cut);
        expectExrError(path, "EXR");
    }
    // Every chunk's payload overwritten with garbage (zip streams that do not inflate).
    std::vector<uint8_t> garbage = bytes;
    for (size_t i = bytes.size() / 2; i < garbage.size(); ++i) garbage[i] = uint8_t(i * 131u);
    writeFile(tempDir() / "garbage.exr", garbage);
    expectExrError(tempDir() / "garbage.exr", "EXR");
}

TEST(HostileExr, HugeDataWindowIsRefusedBeforeAllocating) {
    // A hand-written uncompressed header declaring 65536 x 65536 pixels (64 GiB as RGBA floats).
    test::ExrHeaderBuilder header;
    header.floatChannels(1);
    header.standardAttributes(/*NO_COMPRESSION*/ 0, 65536, 65536);
    const std::vector<uint8_t> f = header.finish(header.bytes.size() + 1 + 65536 * 8);  // every chunk "missing"
    writeFile(tempDir() / "huge_window.exr", f);
    expectExrError(tempDir() / "huge_window.exr", "unsupported data window 65536x65536");
}

// ---- GeometryDesc validation through createBake / createLightPass (GPU) ----
namespace {

struct Geometry {
    std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::vector<uint32_t> leafIds = {1, 1, 1, 2};
    std::vector<uint32_t> indices = {0, 1, 2, 0, 2, 3};
    std::vector<float> transparency = {0.25f, 0.5f};
    uint32_t leafCount = 2;
    GeometryDesc desc() const {
        GeometryDesc g;
        g.positions = positions.data();
        g.vertexCount = uint32_t(positions.size() / 3);
        g.leafIds = leafIds.data();
        g.indices = indices.data();
        g.indexCount = uint32_t(indices.size());
        g.leafCount = leafCount;
        g.leafTransparency = transparency.data();
        return g;
    }
};


// Both creators refuse `g` with InvalidArgument, leave the out pointer null and say `problem`.
void expectRefused(Context* context, const Geometry& g, const std::string& problem) {
    SCOPED_TRACE(problem);
    test::clearCanopyMessages();
    BakeDesc bake;
    bake.geometry = g.desc();
    bake.resolution = 16;
    Bake* b = reinterpret_cast<Bake*>(uintptr_t(1));
    EXPECT_EQ(createBake(context, bake, &b), Result::InvalidArgument);
    EXPECT_EQ(b, nullptr);
    EXPECT_TRUE(test::canopyMessageContains("createBake") || test::canopyMessageContains("bake")) << "no message names the bake";
    EXPECT_TRUE(test::canopyMessageContains(problem)) << "no message says '" << problem << "'";
    for (const auto& m : test::canopyMessages()) EXPECT_FALSE(mentionsNan(m)) << m;
    if (b && b != reinterpret_cast<Bake*>(uintptr_t(1))) destroyBake(b);

    test::clearCanopyMessages();
    LightPassDesc light;
    light.geometry = g.desc();
    light.width = light.height = 16;
    SingleTreeLightPass* p = reinterpret_cast<SingleTreeLightPass*>(uintptr_t(1));
    EXPECT_EQ(createLightPass(context, light, &p), Result::InvalidArgument);
    EXPECT_EQ(p, nullptr);
    EXPECT_TRUE(test::canopyMessageContains(problem)) << "no message says '" << problem << "'";
    if (p && p != reinterpret_cast<SingleTreeLightPass*>(uintptr_t(1))) destroyLightPass(p);
}

}  // namespace

TEST(HostileGeometry, ValidGeometryIsAccepted) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_NE(context, nullptr);
    const Geometry g;
    BakeDesc bake;
    bake.geometry = g.desc();
    bake.resolution = 16;
    Bake* b = nullptr;
    ASSERT_EQ(createBake(context.get(), bake, &b), Result::Success);
    destroyBake(b);
    LightPassDesc light;
    light.geometry = g.desc();
    light.width = light.height = 16;
    SingleTreeLightPass* p = nullptr;
    ASSERT_EQ(createLightPass(context.get(), light, &p), Result::Success);
    destroyLightPass(p);
}

TEST(HostileGeometry, RefusedWithAMessage) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_NE(context, nullptr);
    {
        Geometry g;
        g.positions[4] = std::numeric_limits<float>::quiet_NaN();
        expectRefused(context.get(), g, "vertex 1 has a non-finite position");
    }
    {
        Geometry g;
        g.positions[9] = -std::numeric_limits<float>::infinity();
        expectRefused(context.get(), g, "vertex 3 has a non-finite position");
    }
    {
        Geometry g;
        g.indices[5] = 4;
        expectRefused(context.get(), g, "beyond vertexCount 4");
    }
    {
        Geometry g;
        g.indices[1] = 0xFFFFFFFFu;
        expectRefused(context.get(), g, "beyond vertexCount 4");
    }
    {
        Geometry g;
        g.leafIds[3] = 3;
        expectRefused(context.get(), g, "leaf id 3 > leafCount 2");
    }
    for (float bad : {1.5f, -0.1f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        Geometry g;
        g.transparency[1] = bad;
        expectRefused(context.get(), g, std::isfinite(bad) ? "leaf 2 transparency" : "leaf 2 transparency is not a finite number");
    }
    {
        Geometry g;
        g.indices.pop_back();
        expectRefused(context.get(), g, "not a multiple of 3");
    }
}
