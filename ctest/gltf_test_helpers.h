// Helpers the glTF loader and writer tests share (test_gltf*.cpp): files written by hand with
// GltfBuilder, loads that must succeed or fail naming the file, and the birch asset's path.
#pragma once

#include <canopy/gltf.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "gltf_test_assets.h"
#include "test_host.h"

namespace canopy::gltf_test {

using namespace canopy::scene;
using json = nlohmann::json;
namespace fs = std::filesystem;

inline fs::path tempDir() { return canopy::test::processTempDir(); }

inline void writeFile(const fs::path& path, const void* data, size_t size) { canopy::test::writeBytes(path, data, size); }
inline void writeFile(const fs::path& path, const std::string& s) { writeFile(path, s.data(), s.size()); }
inline std::vector<uint8_t> readFile(const fs::path& path) { return canopy::test::readBytes(path); }

using canopy::test::encodePng;
using canopy::test::GltfBuilder;

// Unit quad in the XY plane (normal +Z), 4 vertices, with uvs.
struct Quad {
    std::vector<float> positions{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    std::vector<float> normals{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    std::vector<float> uvs{0, 1, 1, 1, 1, 0, 0, 0};
    std::vector<uint32_t> idx{0, 1, 2, 0, 2, 3};
};

inline json quadAttributes(GltfBuilder& b, const Quad& q) {
    return {{"POSITION", b.floats(q.positions, "VEC3", 3)}, {"NORMAL", b.floats(q.normals, "VEC3", 3)},
            {"TEXCOORD_0", b.floats(q.uvs, "VEC2", 2)}};
}

inline Scene loadOk(const fs::path& path, const gltf::LoadOptions& options = {}) {
    Scene s;
    std::string error;
    const Result r = gltf::loadScene(path.string(), options, &s, &error);
    EXPECT_EQ(r, Result::Success) << error;
    return s;
}

inline void expectError(const fs::path& path, const char* what) {
    Scene s;
    std::string error;
    const Result r = gltf::loadScene(path.string(), {}, &s, &error);
    EXPECT_EQ(r, Result::InvalidArgument) << what;
    EXPECT_NE(error.find(path.string()), std::string::npos) << what << ": error does not name the file: " << error;
    EXPECT_FALSE(error.empty());
    std::printf("  [%s] %s\n", what, error.c_str());
}

inline void expectVecNear(glm::vec3 a, glm::vec3 b, float eps, const char* what) {
    EXPECT_NEAR(a.x, b.x, eps) << what;
    EXPECT_NEAR(a.y, b.y, eps) << what;
    EXPECT_NEAR(a.z, b.z, eps) << what;
}

// The birch (Sketchfab "Tree Bake Upload" by restlessmonkey, CC-BY-4.0).
inline fs::path birchPath() {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return fs::path(dir ? dir : "ctest/data") / "birch" / "scene.gltf";
}

}  // namespace canopy::gltf_test
