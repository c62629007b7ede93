// `canopy bake` end to end: runs the built runner (CANOPY_RUNNER_EXE) on a small glTF the test
// writes (two unit leaves, one half hidden behind a bark quad: analytic visible areas) and on the
// birch, reloads OUT.glb with canopy::gltf and checks the attributes against the CSV rows, the CSV
// against analytic areas and Eq. 3 by hand, and bad input for a message, a non-zero exit and no output.
#include <canopy/gltf.h>
#include <canopy/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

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
    const fs::path errFile = workDir() / "stderr.txt";
    const std::string command = std::string("\"") + CANOPY_RUNNER_EXE + "\" bake --validation " + args + " 2> \"" +
                                errFile.string() + "\" > /dev/null";
    RunResult r;
    const int status = std::system(command.c_str());
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(errFile);
    std::stringstream s;
    s << in.rdbuf();
    r.err = s.str();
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
    const RunResult r = runCanopy("\"" + in.string() + "\" --occluder Material.002 -o \"" + out.string() +
                                  "\" --leaves-csv \"" + csv.string() + "\" --resolution 64 --mask-size 64");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::string header;
    std::vector<CsvRow> rows;
    ASSERT_TRUE(readCsv(csv, &header, &rows));
    EXPECT_EQ(header, kHeader);
    canopy::gltf::LoadOptions load;
    load.rules.occluder = {"Material.002"};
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

}  // namespace
