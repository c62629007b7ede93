// glTF's COLOR_0 in the sample renderer (docs/picture.md, "COLOR_0"): the vertex colour multiplies the
// base colour of every surface class, rgb the albedo and alpha the coverage, and the COLOR_0 that
// Canopy's bake writes (its display copy of the front ambient) tints nothing.
//  * A lone ground quad with COLOR_0 (0.25, 0.5, 1) under a sun straight down: every pixel of it is
//    C x COLOR_0 x (ambient + sun), glTF's Lambert value, in Canopy and in the baseline.
//  * Leaves, bark and ground side by side (Canopy's crown terms off, so each is a lone surface): a
//    coloured leaf and bark are tinted the same way, an uncoloured leaf is not, and a masked leaf whose
//    COLOR_0 alpha (0.25) is under its cutoff (0.5) is cut from the picture.
//  * The same file after `canopy bake`: the uncoloured leaf now carries Canopy's display COLOR_0, which
//    the loader marks as the bake's and the renderer leaves out (its pixel is C x (sun + its baked
//    front ambient)); the coloured leaf keeps its own COLOR_0, still tinted.
// Tolerance: 2e-3 absolute on linear values of 0.05 to 0.7 (the renderer's float shading, COLOR_0 as
// 16-bit UNORM); a missing multiply is off by at least 0.05 in some channel.
#include <canopy/gltf.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "gltf_test_helpers.h"
#include "render_frame.h"
#include "test_host.h"

using namespace canopy;
namespace fs = std::filesystem;
using gltf_test::json;

namespace {

const glm::vec3 kTint(0.25f, 0.5f, 1.f);
const glm::vec3 kLeafColor(0.3f, 0.6f, 0.2f), kBarkColor(0.5f, 0.35f, 0.2f), kGroundColor(0.6f, 0.55f, 0.5f);

// A horizontal rectangle [x0, x1] x [z0, z1] at height y, facing +Y (counter-clockwise from above).
struct Rect {
    float x0, x1, z0, z1, y;
    bool inside(glm::vec3 p, float margin) const {
        return p.x > x0 + margin && p.x < x1 - margin && p.z > z0 + margin && p.z < z1 - margin && std::abs(p.y - y) < 0.01f;
    }
};
const Rect kGround{-6.f, 6.f, -6.f, 6.f, 0.f};
const Rect kLeaf{-2.f, -0.5f, -0.75f, 0.75f, 1.f}, kBark{0.5f, 2.f, -0.75f, 0.75f, 1.f};
const Rect kPlainLeaf{-0.75f, 0.75f, 1.5f, 2.5f, 1.f}, kCutLeaf{-0.75f, 0.75f, -2.5f, -1.5f, 1.f};
// Open ground: lit by the sun straight down and away from every quad's footprint.
const Rect kOpenGround{2.5f, 5.5f, -5.5f, 5.5f, 0.f};

// A quad mesh of `rect`, with COLOR_0 (rgba per vertex, all alike) when `color` is given.
int addQuad(test::GltfBuilder& b, const std::string& name, const Rect& r, int material, const glm::vec4* color) {
    const std::vector<float> positions{r.x0, r.y, r.z0, r.x0, r.y, r.z1, r.x1, r.y, r.z1, r.x1, r.y, r.z0};
    json attributes = {{"POSITION", b.floats(positions, "VEC3", 3)},
                       {"NORMAL", b.floats({0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0}, "VEC3", 3)},
                       {"TEXCOORD_0", b.floats({0, 0, 0, 1, 1, 1, 1, 0}, "VEC2", 2)}};
    if (color) {
        std::vector<float> rgba;
        for (int v = 0; v < 4; ++v) rgba.insert(rgba.end(), {color->r, color->g, color->b, color->a});
        attributes["COLOR_0"] = b.floats(rgba, "VEC4", 4);
    }
    const int mesh = b.mesh(name, attributes, b.indices(std::vector<uint32_t>{0, 1, 2, 0, 2, 3}), material);
    return b.node({{"mesh", mesh}}, true);
}

json material(const std::string& name, glm::vec3 c, bool masked) {
    json m = {{"name", name}, {"pbrMetallicRoughness", {{"baseColorFactor", {c.r, c.g, c.b, 1.0}}, {"metallicFactor", 0.0}}}};
    if (masked) {
        m["alphaMode"] = "MASK";
        m["alphaCutoff"] = 0.5;
    }
    return m;
}

// The lone coloured ground.
fs::path writeGround(const fs::path& dir) {
    test::GltfBuilder b;
    const glm::vec4 tint(kTint, 1.f);
    addQuad(b, "ground", kGround, b.material(material("ground", kGroundColor, false)), &tint);
    return b.write(dir, "coloured_ground.gltf", false);
}

// Leaves, bark and ground: coloured leaf, bark and ground, an uncoloured leaf, a leaf cut by COLOR_0's alpha.
fs::path writeEveryClass(const fs::path& dir) {
    test::GltfBuilder b;
    const glm::vec4 tint(kTint, 1.f), cut(1.f, 1.f, 1.f, 0.25f);
    const int leaf = b.material(material("leaf", kLeafColor, false));
    addQuad(b, "ground", kGround, b.material(material("ground", kGroundColor, false)), &tint);
    addQuad(b, "leaves_coloured", kLeaf, leaf, &tint);
    addQuad(b, "bark", kBark, b.material(material("bark", kBarkColor, false)), &tint);
    addQuad(b, "leaves_plain", kPlainLeaf, leaf, nullptr);
    addQuad(b, "leaves_cut", kCutLeaf, b.material(material("leaf_masked", kLeafColor, true)), &cut);
    return b.write(dir, "coloured_classes.gltf", false);
}

// A lone flat quad reads as ground to the classifier whatever its name: the bark is named an occluder
// (as `canopy bake --occluder bark` does).
scene::Scene loadOrFail(const fs::path& path) {
    scene::Scene s;
    std::string error;
    gltf::LoadOptions options;
    options.rules.overrides.push_back({"bark", scene::SurfaceClass::Occluder});
    EXPECT_EQ(gltf::loadScene(path.string(), options, &s, &error), Result::Success) << error;
    return s;
}

const scene::Primitive* primitiveNamed(const scene::Scene& s, const std::string& name) {
    for (const scene::Primitive& p : s.primitives)
        if (p.name.find(name) != std::string::npos) return &p;
    return nullptr;
}

// Sun straight down (N.L = 1 on every quad), the camera above and aside, AOVs for the pixels' points.
render::RenderSettings settings(render::Lighting lighting) {
    render::RenderSettings s = test::smallRender(128, 96, 256);
    s.lighting = lighting;
    s.lightDirection = glm::vec3(0, -1, 0);
    s.cameraPosition = glm::vec3(5, 9, 6);
    s.cameraTarget = glm::vec3(0, 0.5f, 0);
    s.aovs = true;
    // Each quad a lone surface: no light the crown scatters, no sky it hides.
    s.crownScatter = s.crownTransmission = s.skyOcclusion = s.crownNeighbours = false;
    return s;
}

// Every pixel whose AOV point lies inside `rect` (5 cm from its edges) with class `aovClass` must be
// `expected`; returns how many were checked.
size_t expectPixels(const test::RenderedFrame& f, const Rect& rect, float aovClass, const std::function<glm::vec3(uint32_t, uint32_t)>& expected,
                    const char* what) {
    const render::AovImages& aov = f.image.aov;
    size_t checked = 0, wrong = 0;
    for (uint32_t y = 0; y < aov.height; ++y)
        for (uint32_t x = 0; x < aov.width; ++x) {
            const float* p = &aov.position[(size_t(y) * aov.width + x) * 4];
            if (p[3] != aovClass || !rect.inside(glm::vec3(p[0], p[1], p[2]), 0.05f)) continue;
            ++checked;
            const float* c = &f.image.rgba[(size_t(y) * f.image.width + x) * 4];
            const glm::vec3 want = expected(x, y);
            const bool near = std::abs(c[0] - want.r) <= 2e-3f && std::abs(c[1] - want.g) <= 2e-3f && std::abs(c[2] - want.b) <= 2e-3f;
            if (!near && wrong++ < 3)
                ADD_FAILURE() << what << " at pixel (" << x << ", " << y << "): (" << c[0] << ", " << c[1] << ", " << c[2]
                              << "), expected (" << want.r << ", " << want.g << ", " << want.b << ")";
        }
    EXPECT_EQ(wrong, 0u) << what << ": " << wrong << " of " << checked << " pixels off";
    return checked;
}

size_t expectPixels(const test::RenderedFrame& f, const Rect& rect, float aovClass, glm::vec3 expected, const char* what) {
    return expectPixels(f, rect, aovClass, [&](uint32_t, uint32_t) { return expected; }, what);
}

bool featureOn(const test::RenderedFrame& f, const char* name) {
    const render::FeatureDecision* d = f.stats.features.find(name);
    EXPECT_TRUE(d) << name;
    return d && d->enabled;
}

}  // namespace

TEST(VertexColors, GroundIsLambertTimesColor0) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = loadOrFail(writeGround(test::processTempDir()));
    ASSERT_EQ(scene.primitives.size(), 1u);
    EXPECT_FALSE(scene.primitives[0].colorsFromBake) << "a file's own COLOR_0 is a vertex colour";
    for (render::Lighting lighting : {render::Lighting::Canopy, render::Lighting::Baseline}) {
        SCOPED_TRACE(lighting == render::Lighting::Canopy ? "Canopy" : "baseline");
        const render::RenderSettings s = settings(lighting);
        const test::RenderedFrame f = test::renderFrameOrFail(scene, s);
        const glm::vec3 expected = kGroundColor * kTint * (s.ambientColor + s.lightColor);
        EXPECT_GT(expectPixels(f, kGround, render::kAovClassReceiver, expected, "coloured ground"), 2000u);
        EXPECT_TRUE(featureOn(f, "vertex_colors"));
    }
}

TEST(VertexColors, EveryClassTintedAndAlphaCuts) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = loadOrFail(writeEveryClass(test::processTempDir()));
    ASSERT_TRUE(primitiveNamed(scene, "leaves_coloured") && primitiveNamed(scene, "bark") && primitiveNamed(scene, "leaves_plain"));
    ASSERT_EQ(primitiveNamed(scene, "leaves_coloured")->surface, scene::SurfaceClass::Foliage);
    ASSERT_EQ(primitiveNamed(scene, "bark")->surface, scene::SurfaceClass::Occluder);
    for (render::Lighting lighting : {render::Lighting::Canopy, render::Lighting::Baseline}) {
        SCOPED_TRACE(lighting == render::Lighting::Canopy ? "Canopy" : "baseline");
        const render::RenderSettings s = settings(lighting);
        const test::RenderedFrame f = test::renderFrameOrFail(scene, s);
        const glm::vec3 light = s.ambientColor + s.lightColor;
        // The lit leaves: V = 1 (nothing above them), the physical leaf's R = C (Lambert in the baseline).
        EXPECT_GT(expectPixels(f, kLeaf, render::kAovClassFoliage, kLeafColor * kTint * light, "coloured leaf"), 100u);
        EXPECT_GT(expectPixels(f, kPlainLeaf, render::kAovClassFoliage, kLeafColor * light, "uncoloured leaf"), 50u);
        EXPECT_GT(expectPixels(f, kBark, render::kAovClassOccluder, kBarkColor * kTint * light, "coloured bark"), 100u);
        EXPECT_GT(expectPixels(f, kOpenGround, render::kAovClassReceiver, kGroundColor * kTint * light, "coloured ground"), 500u);
        // COLOR_0's alpha 0.25 times the factor's 1 is under the cutoff 0.5: no pixel of that leaf.
        EXPECT_EQ(expectPixels(f, kCutLeaf, render::kAovClassFoliage, glm::vec3(0.f), "cut leaf"), 0u);
    }
}

#ifdef CANOPY_RUNNER_PATH
TEST(VertexColors, BakedDisplayColorIsNoAlbedo) {
    CANOPY_REQUIRE_DEVICE();
    const fs::path dir = test::processTempDir();
    const fs::path raw = writeEveryClass(dir), baked = dir / "coloured_classes_baked.glb";
    std::string stderrText;
    ASSERT_EQ(test::runCommand(std::string("\"") + CANOPY_RUNNER_PATH + "\" bake \"" + raw.string() + "\" -o \"" + baked.string() +
                                   "\" --resolution 32 --occluder bark > /dev/null",
                               &stderrText),
              0)
        << stderrText;
    const scene::Scene scene = loadOrFail(baked);
    ASSERT_TRUE(scene.hasBakedAmbient());
    const scene::Primitive* plain = primitiveNamed(scene, "leaves_plain");
    const scene::Primitive* coloured = primitiveNamed(scene, "leaves_coloured");
    ASSERT_TRUE(plain && coloured);
    // The bake gave the uncoloured leaf its display COLOR_0 (front / scale), far from white.
    ASSERT_EQ(plain->colors.size(), plain->positions.size());
    EXPECT_TRUE(plain->colorsFromBake);
    EXPECT_LT(plain->colors[0].r, 0.5f) << "the display copy would tint visibly";
    EXPECT_EQ(scene::vertexColorsOf(*plain), nullptr);
    EXPECT_FALSE(coloured->colorsFromBake) << "the bake keeps a file's own COLOR_0";
    ASSERT_EQ(plain->ambientFront.size(), 4u);
    ASSERT_EQ(coloured->ambientFront.size(), 4u);

    const render::RenderSettings s = settings(render::Lighting::Canopy);
    const test::RenderedFrame f = test::renderFrameOrFail(scene, s);
    EXPECT_TRUE(featureOn(f, "baked_ambient"));
    // A lit leaf seen from its front: C x sun + its baked front ambient (which holds C already); the
    // four corners' bake is one leaf's value (per-leaf Eq. 3).
    EXPECT_GT(expectPixels(f, kPlainLeaf, render::kAovClassFoliage, kLeafColor * s.lightColor + plain->ambientFront[0], "baked plain leaf"), 50u);
    EXPECT_GT(expectPixels(f, kLeaf, render::kAovClassFoliage, kTint * (kLeafColor * s.lightColor + coloured->ambientFront[0]),
                           "baked coloured leaf"),
              100u);
    EXPECT_GT(expectPixels(f, kOpenGround, render::kAovClassReceiver, kGroundColor * kTint * (s.ambientColor + s.lightColor),
                           "coloured ground of the baked file"),
              500u);
}
#endif
