// `canopy bake` end to end: runs the built runner (CANOPY_RUNNER_EXE) on a small glTF the test
// writes (two unit leaves, one half hidden behind a bark quad: analytic visible areas) and on the
// birch, reloads OUT.glb with canopy::gltf and checks the attributes against the CSV rows, the CSV
// against analytic areas and Eq. 3 by hand, and bad input for a message, a non-zero exit and no output.
// One bake driver, one ambient: on an alpha-masked scene `canopy bake` and `canopy render`'s
// render-time bake give identical per-leaf values, and the baked file renders like the scene.
#include <canopy/gltf.h>
#include <canopy/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "image_io.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "test_host.h"

namespace {

namespace fs = std::filesystem;
using canopy::scene::Primitive;
using canopy::scene::Scene;
using canopy::scene::SurfaceClass;

const char* kHeader =
    "leaf,mesh,primitive,first_triangle,triangles,visible_front_px,visible_back_px,visible_front_area,visible_back_area,"
    "unoccluded_area,ao_front_r,ao_front_g,ao_front_b,ao_back_r,ao_back_g,ao_back_b";

fs::path workDir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("canopy_bake_cli_" + std::to_string(::getpid()));
        fs::remove_all(d);
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

struct RunResult {
    int exitCode = -1;
    std::string err;
};

RunResult runCanopy(const std::string& args) {
    RunResult r;
    r.exitCode = canopy::test::runCommand(std::string("\"") + CANOPY_RUNNER_EXE + "\" bake --validation " + args + " > /dev/null", &r.err);
    return r;
}

std::string base64(const std::vector<uint8_t>& bytes) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t v = (uint32_t(bytes[i]) << 16) | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                           (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
        out += t[(v >> 18) & 63];
        out += t[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? t[(v >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? t[v & 63] : '=';
    }
    return out;
}

// Two leaves (mesh 0 "leaves", material "leaf"): unit squares in z = 0 facing +z at x in [0,1]
// and [2,3]; an occluder (mesh 1, material "bark") at z = 0.5 over x in [0, 0.5] hides half of
// the first leaf's front from the +Z view and nothing else.
void writeSmallScene(const fs::path& path) {
    std::vector<float> leafPos = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0, 3, 0, 0, 3, 1, 0, 2, 1, 0};
    std::vector<uint32_t> leafIdx = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
    std::vector<float> barkPos = {-0.01f, -0.01f, 0.5f, 0.5f, -0.01f, 0.5f, 0.5f, 1.01f, 0.5f, -0.01f, 1.01f, 0.5f};
    std::vector<uint32_t> barkIdx = {0, 1, 2, 0, 2, 3};
    std::vector<uint8_t> bin;
    const auto append = [&bin](const void* p, size_t n) {
        const auto* b = static_cast<const uint8_t*>(p);
        bin.insert(bin.end(), b, b + n);
    };
    append(leafPos.data(), leafPos.size() * 4);   // view 0: 96 bytes
    append(leafIdx.data(), leafIdx.size() * 4);   // view 1: 48 bytes
    append(barkPos.data(), barkPos.size() * 4);   // view 2: 48 bytes
    append(barkIdx.data(), barkIdx.size() * 4);   // view 3: 24 bytes
    std::ostringstream j;
    j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],)"
      << R"("nodes":[{"mesh":0,"name":"leaves"},{"mesh":1,"name":"trunk"}],)"
      << R"("materials":[{"name":"leaf","doubleSided":true},{"name":"bark"}],)"
      << R"("meshes":[{"name":"leaves","primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]},)"
      << R"({"name":"trunk","primitives":[{"attributes":{"POSITION":2},"indices":3,"material":1}]}],)"
      << R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[3,1,0]},)"
      << R"({"bufferView":1,"componentType":5125,"count":12,"type":"SCALAR"},)"
      << R"({"bufferView":2,"componentType":5126,"count":4,"type":"VEC3","min":[-0.01,-0.01,0.5],"max":[0.5,1.01,0.5]},)"
      << R"({"bufferView":3,"componentType":5125,"count":6,"type":"SCALAR"}],)"
      << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},{"buffer":0,"byteOffset":96,"byteLength":48},)"
      << R"({"buffer":0,"byteOffset":144,"byteLength":48},{"buffer":0,"byteOffset":192,"byteLength":24}],)"
      << R"("buffers":[{"byteLength":)" << bin.size() << R"(,"uri":"data:application/octet-stream;base64,)" << base64(bin)
      << R"("}]})";
    std::ofstream(path) << j.str();
}

struct CsvRow {
    std::vector<double> v;   // the 16 columns, as numbers
    double operator[](size_t i) const { return v[i]; }
};

bool readCsv(const fs::path& path, std::string* header, std::vector<CsvRow>* rows) {
    std::ifstream in(path);
    if (!in) return false;
    std::getline(in, *header);
    for (std::string line; std::getline(in, line);) {
        CsvRow row;
        std::stringstream s(line);
        for (std::string cell; std::getline(s, cell, ',');) row.v.push_back(std::strtod(cell.c_str(), nullptr));
        EXPECT_EQ(row.v.size(), 16u) << line;
        if (row.v.size() == 16) rows->push_back(row);
    }
    return true;
}

bool noPartialFiles() {
    for (const auto& e : fs::directory_iterator(workDir()))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) return false;
    return true;
}

// Every CSV row's values are on the vertices of its leaf's first triangle in the reloaded file
// (for a mesh instanced more than once, only its first instance's rows are stored).
void expectAttributesMatchCsv(const Scene& s, const std::vector<CsvRow>& rows) {
    std::map<std::pair<int, int>, const Primitive*> firstInstance;
    for (const Primitive& p : s.primitives)
        if (p.surface == SurfaceClass::Foliage) firstInstance.emplace(std::make_pair(p.gltfMesh, p.gltfPrimitive), &p);
    std::map<std::tuple<int, int, int>, bool> seen;
    size_t checked = 0;
    for (const CsvRow& r : rows) {
        const auto key = std::make_tuple(int(r[1]), int(r[2]), int(r[3]));
        if (seen[key]) continue;
        seen[key] = true;
        auto it = firstInstance.find({int(r[1]), int(r[2])});
        ASSERT_NE(it, firstInstance.end()) << "leaf " << r[0];
        const Primitive& p = *it->second;
        ASSERT_EQ(p.ambientFront.size(), p.positions.size());
        ASSERT_EQ(p.ambientBack.size(), p.positions.size());
        ASSERT_EQ(p.visibility.size(), p.positions.size());
        ASSERT_LT(size_t(r[3]) * 3 + 2, p.indices.size());
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = p.indices[size_t(r[3]) * 3 + size_t(k)];
            EXPECT_EQ(p.visibility[v].x, float(r[5])) << "leaf " << r[0];
            EXPECT_EQ(p.visibility[v].y, float(r[6])) << "leaf " << r[0];
            for (int c = 0; c < 3; ++c) {
                EXPECT_EQ(p.ambientFront[v][c], float(r[10 + size_t(c)])) << "leaf " << r[0] << " channel " << c;
                EXPECT_EQ(p.ambientBack[v][c], float(r[13 + size_t(c)])) << "leaf " << r[0] << " channel " << c;
            }
        }
        ++checked;
    }
    EXPECT_GT(checked, 0u);
}

TEST(BakeCli, SmallSceneAreasAndEq3MatchAnalyticValues) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path in = workDir() / "small.gltf", out = workDir() / "small_out.glb", csv = workDir() / "small.csv";
    writeSmallScene(in);
    const RunResult r = runCanopy("\"" + in.string() + "\" -o \"" + out.string() + "\" --leaves-csv \"" + csv.string() +
                                  "\" --resolution 256 --exponent 2 --ambient 2,1,0.5 --leaf-transparency 0.4");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::string header;
    std::vector<CsvRow> rows;
    ASSERT_TRUE(readCsv(csv, &header, &rows));
    EXPECT_EQ(header, kHeader);
    ASSERT_EQ(rows.size(), 2u);
    // Bounding cube edge 3 -> texel 3/256 (plus the framing margin); a unit square edge moves by at most one texel row.
    const double tolArea = 2.5 * 3.0 / 256.0;
    const double expectedFront[2] = {0.5, 1.0}, expectedBack[2] = {1.0, 1.0};
    for (size_t l = 0; l < 2; ++l) {
        const CsvRow& row = rows[l];
        EXPECT_EQ(row[0], double(l + 1));
        EXPECT_EQ(row[1], 0.0);
        EXPECT_EQ(row[2], 0.0);
        EXPECT_EQ(row[4], 2.0);
        // Which leaf a row is comes from its first triangle: 0 (x in [0,1]) or 2 (x in [2,3]).
        const size_t which = row[3] == 0 ? 0 : 1;
        EXPECT_EQ(row[3], which == 0 ? 0.0 : 2.0);
        EXPECT_NEAR(row[7], expectedFront[which], tolArea) << "leaf " << l + 1;
        EXPECT_NEAR(row[8], expectedBack[which], tolArea) << "leaf " << l + 1;
        EXPECT_NEAR(row[9], 1.0, 1e-6);   // a*(|nx|+|ny|+|nz|)*coverage = 1
        EXPECT_GT(row[5], 0.0);
        // Eq. 3 by hand, per-leaf V0 = unoccluded area: A = C I r^n + alpha C' I' r'^n, I = (2, 1, 0.5).
        const double rf = row[7] / row[9], rb = row[8] / row[9];
        const double env[3] = {2, 1, 0.5};
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(row[10 + size_t(c)], env[c] * (rf * rf + 0.4 * rb * rb), 1e-5 * env[c]) << "leaf " << l + 1;
            EXPECT_NEAR(row[13 + size_t(c)], env[c] * (rb * rb + 0.4 * rf * rf), 1e-5 * env[c]) << "leaf " << l + 1;
        }
        // And against the analytic areas (the half-hidden leaf's front: (0.5)^2 = 0.25).
        const double af = expectedFront[which], ab = expectedBack[which];
        EXPECT_NEAR(row[11], af * af + 0.4 * ab * ab, 0.1);
    }
    Scene reloaded;
    std::string error;
    ASSERT_EQ(canopy::gltf::loadScene(out.string(), {}, &reloaded, &error), canopy::Result::Success) << error;
    EXPECT_TRUE(reloaded.hasBakedAmbient());
    EXPECT_EQ(reloaded.leaves.size(), rows.size());
    expectAttributesMatchCsv(reloaded, rows);
    EXPECT_TRUE(noPartialFiles());
}

TEST(BakeCli, BirchAttributesMatchCsvRows) {
    CANOPY_REQUIRE_DEVICE();
    const char* assets = std::getenv("CANOPY_ASSETS_DIR");
    ASSERT_NE(assets, nullptr);
    const fs::path in = fs::path(assets) / "birch" / "scene.gltf";
    const fs::path out = workDir() / "birch_out.glb", csv = workDir() / "birch.csv";
    const RunResult r = runCanopy("\"" + in.string() + "\" -o \"" + out.string() +
                                  "\" --leaves-csv \"" + csv.string() + "\" --resolution 64 --mask-size 64");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::string header;
    std::vector<CsvRow> rows;
    ASSERT_TRUE(readCsv(csv, &header, &rows));
    EXPECT_EQ(header, kHeader);
    canopy::gltf::LoadOptions load;  // no overrides: the classes are read back from the baked file
    Scene reloaded;
    std::string error;
    ASSERT_EQ(canopy::gltf::loadScene(out.string(), load, &reloaded, &error), canopy::Result::Success) << error;
    EXPECT_EQ(reloaded.leaves.size(), rows.size());
    EXPECT_TRUE(reloaded.hasBakedAmbient());
    expectAttributesMatchCsv(reloaded, rows);
    // The birch's leaves are alpha-masked: the unoccluded area counts only the kept part of each
    // leaf, so no side can show more than it (up to raster quantisation) and some leaves are hidden.
    size_t hidden = 0;
    for (const CsvRow& row : rows) {
        EXPECT_GE(row[9], 0.0);
        hidden += row[5] + row[6] == 0;
    }
    EXPECT_GT(hidden, 0u);
}

struct BadCase {
    const char* name;
    std::string args;
    std::string expect;   // substring stderr must contain
};

TEST(BakeCli, BadInputIsRefusedByNameAndWritesNothing) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path small = workDir() / "bad_in.gltf";
    writeSmallScene(small);
    // A truncated .glb: bake once, then cut the file in half.
    const fs::path good = workDir() / "good.glb", truncated = workDir() / "truncated.glb";
    ASSERT_EQ(runCanopy("\"" + small.string() + "\" -o \"" + good.string() + "\" --resolution 32").exitCode, 0);
    {
        std::ifstream g(good, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(g)), {});
        std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    }
    // Not an EXR: a PNG and a text file named .exr.
    const fs::path png = workDir() / "env.png", fakeExr = workDir() / "env.exr";
    fs::copy_file(fs::path(std::getenv("CANOPY_ASSETS_DIR")) / "birch" / "textures" / "Leaves_diffuse.png", png,
                  fs::copy_options::overwrite_existing);
    std::ofstream(fakeExr) << "not an exr";
    const std::string in = "\"" + small.string() + "\"";
    const std::vector<BadCase> cases = {
        {"exponent 0", in + " --exponent 0", "--exponent"},
        {"exponent negative", in + " --exponent -1.5", "--exponent"},
        {"env png", in + " --env \"" + png.string() + "\"", png.string()},
        {"env fake exr", in + " --env \"" + fakeExr.string() + "\"", fakeExr.string()},
        {"missing file", "\"" + (workDir() / "missing.gltf").string() + "\"", "missing.gltf"},
        {"truncated glb", "\"" + truncated.string() + "\"", "truncated.glb"},
        {"resolution", in + " --resolution 8", "--resolution"},
        {"normalisation", in + " --normalisation median", "--normalisation"},
    };
    for (const BadCase& c : cases) {
        const fs::path out = workDir() / "bad_out.glb", csv = workDir() / "bad_out.csv";
        const RunResult r = runCanopy(c.args + " -o \"" + out.string() + "\" --leaves-csv \"" + csv.string() + "\"");
        EXPECT_NE(r.exitCode, 0) << c.name;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": stderr does not name '" << c.expect << "':\n" << r.err;
        EXPECT_NE(r.err.find("error"), std::string::npos) << c.name;
        EXPECT_EQ(r.err.find(" nan"), std::string::npos) << c.name;
        EXPECT_EQ(r.err.find("-nan"), std::string::npos) << c.name;
        EXPECT_FALSE(fs::exists(out)) << c.name;
        EXPECT_FALSE(fs::exists(csv)) << c.name;
        EXPECT_TRUE(noPartialFiles()) << c.name;
    }
}

// ---- one driver, one ambient: `canopy bake` against the render-time bake of `canopy render` ----

// A glTF mesh for writeScene: positions, normals, uvs (may be empty), indices, one material.
struct MeshData {
    std::string name;
    int material = 0;
    std::vector<float> positions, normals, uvs;
    std::vector<uint32_t> indices;
};

// Writes `meshes` (one node each) with `materialsJson` (the JSON array) and buffers as a data URI.
void writeScene(const fs::path& path, const std::vector<MeshData>& meshes, const std::string& materialsJson,
                const std::string& imagesJson) {
    std::vector<uint8_t> bin;
    std::ostringstream views, accessors, meshJson, nodes;
    int view = 0;
    const auto addView = [&](const void* data, size_t bytes) {
        views << (view ? "," : "") << R"({"buffer":0,"byteOffset":)" << bin.size() << R"(,"byteLength":)" << bytes << "}";
        const auto* b = static_cast<const uint8_t*>(data);
        bin.insert(bin.end(), b, b + bytes);
        return view++;
    };
    for (size_t m = 0; m < meshes.size(); ++m) {
        const MeshData& d = meshes[m];
        const size_t vertices = d.positions.size() / 3;
        float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
        for (size_t v = 0; v < vertices; ++v)
            for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], d.positions[3 * v + size_t(c)]), hi[c] = std::max(hi[c], d.positions[3 * v + size_t(c)]);
        const int first = view;
        accessors << (m ? "," : "") << R"({"bufferView":)" << addView(d.positions.data(), d.positions.size() * 4)
                  << R"(,"componentType":5126,"count":)" << vertices << R"(,"type":"VEC3","min":[)" << lo[0] << "," << lo[1]
                  << "," << lo[2] << "],\"max\":[" << hi[0] << "," << hi[1] << "," << hi[2] << "]}";
        accessors << R"(,{"bufferView":)" << addView(d.normals.data(), d.normals.size() * 4)
                  << R"(,"componentType":5126,"count":)" << vertices << R"(,"type":"VEC3"})";
        accessors << R"(,{"bufferView":)" << addView(d.indices.data(), d.indices.size() * 4)
                  << R"(,"componentType":5125,"count":)" << d.indices.size() << R"(,"type":"SCALAR"})";
        std::string attributes = R"("POSITION":)" + std::to_string(first) + R"(,"NORMAL":)" + std::to_string(first + 1);
        if (!d.uvs.empty()) {
            accessors << R"(,{"bufferView":)" << addView(d.uvs.data(), d.uvs.size() * 4)
                      << R"(,"componentType":5126,"count":)" << vertices << R"(,"type":"VEC2"})";
            attributes += R"(,"TEXCOORD_0":)" + std::to_string(first + 3);
        }
        meshJson << (m ? "," : "") << R"({"name":")" << d.name << R"(","primitives":[{"attributes":{)" << attributes
                 << R"(},"indices":)" << first + 2 << R"(,"material":)" << d.material << "}]}";
        nodes << (m ? "," : "") << R"({"mesh":)" << m << R"(,"name":")" << d.name << R"("})";
    }
    std::ostringstream sceneNodes;
    for (size_t m = 0; m < meshes.size(); ++m) sceneNodes << (m ? "," : "") << m;
    std::ostringstream j;
    j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[)" << sceneNodes.str() << "]}],"
      << R"("nodes":[)" << nodes.str() << "]," << R"("materials":)" << materialsJson << "," << imagesJson
      << R"("meshes":[)" << meshJson.str() << "]," << R"("accessors":[)" << accessors.str() << "],"
      << R"("bufferViews":[)" << views.str() << "],"
      << R"("buffers":[{"byteLength":)" << bin.size() << R"(,"uri":"data:application/octet-stream;base64,)" << base64(bin)
      << R"("}]})";
    std::ofstream(path) << j.str();
}

// An axis-aligned box (occluder) or, with height 0, a ground square facing +y.
MeshData boxMesh(const std::string& name, int material, glm::vec3 lo, glm::vec3 hi) {
    MeshData d;
    d.name = name;
    d.material = material;
    const auto face = [&](glm::vec3 o, glm::vec3 u, glm::vec3 v) {
        const glm::vec3 n = glm::normalize(glm::cross(u, v));
        const uint32_t base = uint32_t(d.positions.size() / 3);
        for (const glm::vec3& p : {o, o + u, o + u + v, o + v}) {
            d.positions.insert(d.positions.end(), {p.x, p.y, p.z});
            d.normals.insert(d.normals.end(), {n.x, n.y, n.z});
        }
        d.indices.insert(d.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    };
    const glm::vec3 e = hi - lo;
    face({lo.x, hi.y, hi.z}, {e.x, 0, 0}, {0, 0, -e.z});   // top (+y)
    if (e.y > 0) {
        face(lo, {e.x, 0, 0}, {0, 0, e.z});                  // bottom (-y)
        face(lo, {0, e.y, 0}, {e.x, 0, 0});                  // -z
        face({lo.x, lo.y, hi.z}, {e.x, 0, 0}, {0, e.y, 0});  // +z
        face(lo, {0, 0, e.z}, {0, e.y, 0});                  // -x
        face({hi.x, lo.y, lo.z}, {0, e.y, 0}, {0, 0, e.z});  // +x
    }
    return d;
}

// A masked tree: `leaves` textured cards (alpha-masked ellipse, base colour factor (0.6, 0.9, 0.4))
// scattered in a crown around a trunk box, over a ground square. The index list holds every card's
// first triangle, then every card's second one, so no leaf's triangles are contiguous.
void writeMaskedTree(const fs::path& dir, uint32_t leaves) {
    constexpr uint32_t kMask = 64;
    std::vector<uint8_t> rgba(kMask * kMask * 4);
    for (uint32_t y = 0; y < kMask; ++y)
        for (uint32_t x = 0; x < kMask; ++x) {
            const double u = (x + 0.5) / kMask - 0.5, v = (y + 0.5) / kMask - 0.5;
            uint8_t* t = &rgba[(size_t(y) * kMask + x) * 4];
            t[0] = uint8_t(120 + x), t[1] = uint8_t(200 - y), t[2] = 60;
            t[3] = (u * u) / 0.22 + (v * v) / 0.16 <= 1.0 ? 255 : 0;   // an ellipse, ~60% of the card
        }
    std::string error;
    ASSERT_TRUE(canopy::image::writePng((dir / "leaf_mask.png").string(), kMask, kMask, rgba.data(), &error)) << error;
    MeshData cards;
    cards.name = "leaves";
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.f, 1.f);
    std::vector<uint32_t> second;
    for (uint32_t l = 0; l < leaves; ++l) {
        glm::vec3 c;
        do c = {unit(rng), unit(rng), unit(rng)};
        while (glm::length(c) > 1.f);
        c = glm::vec3(0.f, 2.2f, 0.f) + 1.1f * c;
        const glm::vec3 u = 0.35f * glm::normalize(glm::vec3(unit(rng), unit(rng), unit(rng)) + glm::vec3(1e-3f));
        const glm::vec3 v = 0.35f * glm::normalize(glm::cross(u, glm::vec3(unit(rng), unit(rng), unit(rng)) + glm::vec3(0, 1e-3f, 0)));
        const glm::vec3 n = glm::normalize(glm::cross(u, v));
        const uint32_t base = uint32_t(cards.positions.size() / 3);
        const glm::vec3 corners[4] = {c - 0.5f * u - 0.5f * v, c + 0.5f * u - 0.5f * v, c + 0.5f * u + 0.5f * v, c - 0.5f * u + 0.5f * v};
        const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
        for (int k = 0; k < 4; ++k) {
            cards.positions.insert(cards.positions.end(), {corners[k].x, corners[k].y, corners[k].z});
            cards.normals.insert(cards.normals.end(), {n.x, n.y, n.z});
            cards.uvs.insert(cards.uvs.end(), {uv[2 * k], uv[2 * k + 1]});
        }
        cards.indices.insert(cards.indices.end(), {base, base + 1, base + 2});
        second.insert(second.end(), {base, base + 2, base + 3});
    }
    cards.indices.insert(cards.indices.end(), second.begin(), second.end());
    const std::string materials =
        R"([{"name":"leaf","alphaMode":"MASK","alphaCutoff":0.5,"doubleSided":true,)"
        R"("pbrMetallicRoughness":{"baseColorFactor":[0.6,0.9,0.4,1],"baseColorTexture":{"index":0}}},)"
        R"({"name":"bark","pbrMetallicRoughness":{"baseColorFactor":[0.3,0.2,0.12,1]}},)"
        R"({"name":"soil","pbrMetallicRoughness":{"baseColorFactor":[0.35,0.33,0.25,1]}}])";
    const std::string images = R"("textures":[{"source":0}],"images":[{"uri":"leaf_mask.png"}],)";
    writeScene(dir / "masked_tree.gltf",
               {cards, boxMesh("trunk", 1, {-0.12f, 0.f, -0.12f}, {0.12f, 2.4f, 0.12f}),
                boxMesh("ground", 2, {-4.f, 0.f, -4.f}, {4.f, 0.f, 4.f})},
               materials, images);
}

// The scene as `canopy render` prepares it: loaded with its default options, then its render-time
// bake with its default --bake-resolution and the renderer's ambient (samples/canopy/cmd_render.cpp).
bool renderTimeBake(const fs::path& gltf, Scene* scene, std::string* error) {
    if (canopy::gltf::loadScene(gltf.string(), {}, scene, error) != canopy::Result::Success) return false;
    canopy::render::SceneBakeSettings bake;
    bake.resolution = 256;
    bake.ambientColor = glm::dvec3(canopy::render::RenderSettings{}.ambientColor);
    return canopy::render::bakeSceneInPlace(*canopy::test::testHost(), *scene, bake, nullptr, error);
}

TEST(BakeCli, CanopyBakeAndTheRenderTimeBakeGiveIdenticalLeavesOnAMaskedScene) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path in = workDir() / "masked_tree.gltf", out = workDir() / "masked_tree_baked.glb",
                   csv = workDir() / "masked_tree.csv";
    writeMaskedTree(workDir(), 60);
    // Both with their defaults: nothing but the input and the outputs on the command line.
    const RunResult r = runCanopy("\"" + in.string() + "\" -o \"" + out.string() + "\" --leaves-csv \"" + csv.string() + "\"");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    Scene rendered;
    std::string error;
    ASSERT_TRUE(renderTimeBake(in, &rendered, &error)) << error;
    ASSERT_EQ(rendered.leaves.size(), 60u);
    std::string header;
    std::vector<CsvRow> rows;
    ASSERT_TRUE(readCsv(csv, &header, &rows));
    ASSERT_EQ(rows.size(), rendered.leaves.size());
    // Per leaf: the CSV row of `canopy bake` against the render-time bake's values on the leaf's vertices.
    for (size_t l = 0; l < rows.size(); ++l) {
        const canopy::scene::Leaf& leaf = rendered.leaves[l];
        const Primitive& p = rendered.primitives[leaf.primitive];
        ASSERT_EQ(rows[l][3], double(leaf.firstTriangle)) << "leaf " << l + 1;
        const uint32_t v = p.indices[3 * size_t(leaf.firstTriangle)];
        EXPECT_EQ(p.visibility[v].x, float(rows[l][5])) << "leaf " << l + 1;
        EXPECT_EQ(p.visibility[v].y, float(rows[l][6])) << "leaf " << l + 1;
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(p.ambientFront[v][c], float(rows[l][10 + size_t(c)])) << "leaf " << l + 1 << " channel " << c;
            EXPECT_EQ(p.ambientBack[v][c], float(rows[l][13 + size_t(c)])) << "leaf " << l + 1 << " channel " << c;
        }
        // The unoccluded area is a*(|nx|+|ny|+|nz|)*coverage with a = 0.35^2 and the ellipse keeping
        // pi*sqrt(0.22*0.16) = 0.589 of each card: the mask is what the bake measured.
        const glm::vec3 e1 = p.positions[p.indices[3 * size_t(leaf.firstTriangle) + 1]] - p.positions[v];
        const glm::vec3 e2 = p.positions[p.indices[3 * size_t(leaf.firstTriangle) + 2]] - p.positions[v];
        const glm::vec3 n = glm::normalize(glm::cross(e1, e2));
        const double coverage = rows[l][9] / (0.1225 * double(std::abs(n.x) + std::abs(n.y) + std::abs(n.z)));
        EXPECT_NEAR(coverage, 0.589, 0.02) << "leaf " << l + 1;
    }
    // And every foliage vertex of the written file carries exactly the render-time bake's values.
    Scene baked;
    ASSERT_EQ(canopy::gltf::loadScene(out.string(), {}, &baked, &error), canopy::Result::Success) << error;
    ASSERT_EQ(baked.primitives.size(), rendered.primitives.size());
    for (size_t i = 0; i < baked.primitives.size(); ++i) {
        EXPECT_EQ(baked.primitives[i].ambientFront, rendered.primitives[i].ambientFront) << rendered.primitives[i].name;
        EXPECT_EQ(baked.primitives[i].ambientBack, rendered.primitives[i].ambientBack) << rendered.primitives[i].name;
        EXPECT_EQ(baked.primitives[i].visibility, rendered.primitives[i].visibility) << rendered.primitives[i].name;
    }
}

struct ImageDifference {
    int maxAbs = 0;          // 8-bit steps, over R, G, B
    double meanAbs = 0.0;    // 8-bit steps, over every R, G, B value
};

ImageDifference compareImages(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, std::vector<uint8_t>* diff) {
    ImageDifference d;
    diff->assign(a.size(), 255);
    size_t values = 0;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
        if (i % 4 == 3) continue;
        const int delta = std::abs(int(a[i]) - int(b[i]));
        d.maxAbs = std::max(d.maxAbs, delta);
        d.meanAbs += delta;
        (*diff)[i] = uint8_t(std::min(255, 16 * delta));
        ++values;
    }
    d.meanAbs /= double(std::max<size_t>(values, 1));
    return d;
}

// Issue 12 item 4: "bake, then render" gives the picture "render" gives. Scene S is rendered as
// `canopy render S` does (render-time bake, renderer defaults); bake(S) is `canopy bake S -o S.glb`
// with its defaults, rendered with the same settings (the file's baked ambient is used, no bake).
// Tolerance: max |diff| <= 2/255 and mean |diff| < 0.5/255 over R, G, B. Both pictures come from the
// same per-vertex floats today (measured: identical, max 0); the margin admits a COLOR_0 stored
// normalised in [0, 1] with its scale beside it (16-bit quantisation of A moves a tonemapped value by
// well under one step), while the brightness of a wrong ambient (white instead of the sky: ~2x on the
// leaves) or a colour factor applied twice is tens of steps.
TEST(BakeCli, BakedFileRendersLikeTheSceneItWasBakedFrom) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path in = workDir() / "masked_tree.gltf", out = workDir() / "masked_tree_render.glb";
    writeMaskedTree(workDir(), 60);
    const RunResult r = runCanopy("\"" + in.string() + "\" -o \"" + out.string() + "\"");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    Scene scene, baked;
    std::string error;
    ASSERT_TRUE(renderTimeBake(in, &scene, &error)) << error;
    ASSERT_EQ(canopy::gltf::loadScene(out.string(), {}, &baked, &error), canopy::Result::Success) << error;
    ASSERT_TRUE(baked.hasBakedAmbient());
    canopy::render::RenderSettings settings;
    settings.width = 128;
    settings.height = 96;
    settings.lightMapSize = 256;
    settings.shadowMapSize = 512;
    const std::string outputDir = canopy::test::env("CANOPY_TEST_OUTPUT_DIR", "test-output");
    for (const auto& [terms, name] : {std::pair{canopy::render::Terms::Ambient, "ambient"},
                                      std::pair{canopy::render::Terms::Complete, "complete"}}) {
        settings.terms = terms;
        canopy::render::RenderedImage fromScene, fromFile;
        ASSERT_TRUE(canopy::render::renderScene(*canopy::test::testHost(), scene, settings, &fromScene, nullptr, &error)) << error;
        ASSERT_TRUE(canopy::render::renderScene(*canopy::test::testHost(), baked, settings, &fromFile, nullptr, &error)) << error;
        ASSERT_EQ(fromScene.rgba8.size(), fromFile.rgba8.size());
        std::vector<uint8_t> diff;
        const ImageDifference d = compareImages(fromScene.rgba8, fromFile.rgba8, &diff);
        std::printf("render(S) vs render(bake(S)), %s: max |diff| %d/255, mean |diff| %.4f/255\n", name, d.maxAbs, d.meanAbs);
        const bool agree = d.maxAbs <= 2 && d.meanAbs < 0.5;
        EXPECT_TRUE(agree) << name << ": max " << d.maxAbs << "/255, mean " << d.meanAbs << "/255; images in " << outputDir;
        if (!agree) {
            fs::create_directories(outputDir);
            const std::string stem = outputDir + "/bake_then_render_" + name;
            canopy::image::writePng(stem + "-render.png", 128, 96, fromScene.rgba8.data(), &error);
            canopy::image::writePng(stem + "-baked.png", 128, 96, fromFile.rgba8.data(), &error);
            canopy::image::writePng(stem + "-diff.png", 128, 96, diff.data(), &error);
        }
    }
}

}  // namespace
