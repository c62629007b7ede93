// Per-pixel AOVs (issue 13 item 5) against analytic scenes and the exact ray cast:
//  * a single leaf quad: every pixel whose centre ray meets the quad has class foliage, P = the ray's
//    hit on the quad's plane, N = the quad's normal turned to the camera, V = 1 (nothing in front);
//    every other pixel is class 0 with V = 1;
//  * a leaf quad above a ground (receiver), light straight down: V of the ground = the leaf's
//    transparency under it and 1 beside it, as the ray cast from each pixel's P says (Canopy); the
//    shadow map's visibility, 0 under the opaque caster (baseline);
//  * an occluder is class 2 and its shadow on the ground is 0 (Canopy with its occluders' depth map).
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdio>

#include "aov_reference.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

constexpr float kLeafAlpha = 0.3f;

scene::Material material(const char* name, glm::vec4 color, float transparency = 0.3f, bool doubleSided = false) {
    scene::Material m;
    m.name = name;
    m.baseColor = color;
    m.transparency = transparency;
    m.doubleSided = doubleSided;
    return m;
}

// Materials 0 leaf, 1 ground, 2 board. A horizontal leaf quad at y = 2 (its normal +Y), optionally a ground
// (8 x 8 at y = 0) and an opaque board (occluder) at y = 1 off to the side.
scene::Scene quadScene(bool ground, bool board) {
    scene::Scene s;
    s.materials = {material("leaf", {0.1f, 0.6f, 0.1f, 1.f}, kLeafAlpha, true), material("ground", {0.5f, 0.4f, 0.3f, 1.f}),
                   material("board", {0.2f, 0.2f, 0.2f, 1.f})};
    scene::Primitive leaf = test::quadPrimitive("leaf", scene::SurfaceClass::Foliage, 0, {-0.6f, 2, 0.6f}, {1.2f, 0, 0}, {0, 0, -1.2f});
    leaf.leafIds.assign(4, 1);
    s.primitives.push_back(leaf);
    s.leaves.push_back({0, 0, 2, kLeafAlpha});
    if (ground) s.primitives.push_back(test::quadPrimitive("ground", scene::SurfaceClass::Receiver, 1, {-4, 0, 4}, {8, 0, 0}, {0, 0, -8}));
    if (board)
        s.primitives.push_back(test::quadPrimitive("board", scene::SurfaceClass::Occluder, 2, {1.5f, 1, 0.5f}, {1, 0, 0}, {0, 0, -1}));
    return s;
}

render::RenderSettings aovSettings(render::Lighting lighting) {
    render::RenderSettings s;
    s.lighting = lighting;
    // V against the ray cast of the leaf transparency alpha: the paper's leaf, whose light map passes
    // alpha straight (the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    s.leafModel = render::LeafModel::Paper;
    s.width = 80;
    s.height = 60;
    s.lightMapSize = 128;
    s.shadowMapSize = 512;
    s.lightDirection = glm::vec3(0, -1, 0);
    s.cameraPosition = glm::vec3(3.f, 5.f, 2.f);
    s.cameraTarget = glm::vec3(0.f, 0.5f, 0.f);
    s.aovs = true;
    return s;
}

struct Frame {
    render::RenderedImage image;
    render::RenderStats stats;
};

Frame renderAovs(const scene::Scene& scene, const render::RenderSettings& settings) {
    Frame f;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, settings, &f.image, &f.stats, &error)) << error;
    EXPECT_EQ(f.image.aov.width, settings.width);
    EXPECT_EQ(f.image.aov.height, settings.height);
    EXPECT_EQ(f.image.aov.lightCount, 1u);
    return f;
}

// The world ray through pixel (x, y)'s centre, from the frame's camera (Vulkan clip: y down, depth 0..1).
void pixelRay(const Frame& f, const scene::Scene& scene, uint32_t x, uint32_t y, glm::dvec3* origin, glm::dvec3* direction) {
    glm::vec3 lo, hi;
    render::sceneBounds(scene, &lo, &hi);
    const render::RenderedImage& img = f.image;
    const glm::mat4 viewProj = render::cameraViewProj(f.stats.camera, float(img.width) / float(img.height), lo, hi);
    const glm::dmat4 inverse = glm::inverse(glm::dmat4(viewProj));
    const double ndcX = (2.0 * x + 1.0) / img.width - 1.0, ndcY = (2.0 * y + 1.0) / img.height - 1.0;
    const glm::dvec4 nearPoint = inverse * glm::dvec4(ndcX, ndcY, 0.0, 1.0), farPoint = inverse * glm::dvec4(ndcX, ndcY, 1.0, 1.0);
    *origin = glm::dvec3(nearPoint) / nearPoint.w;
    *direction = glm::normalize(glm::dvec3(farPoint) / farPoint.w - *origin);
}

glm::vec3 aovVec(const std::vector<float>& plane, const render::AovImages& a, uint32_t x, uint32_t y) {
    const float* p = &plane[(size_t(y) * a.width + x) * 4];
    return {p[0], p[1], p[2]};
}

test::AovPlanes planesOf(const render::AovImages& a) {
    test::AovPlanes p;
    p.width = a.width;
    p.height = a.height;
    for (size_t i = 0; i < size_t(a.width) * a.height; ++i) {
        p.positionClass.emplace_back(a.position[4 * i], a.position[4 * i + 1], a.position[4 * i + 2], a.position[4 * i + 3]);
        p.v.push_back(a.visibility[4 * i]);
    }
    return p;
}

}  // namespace

TEST(Aov, SingleQuadPositionNormalClassAndVisibility) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = quadScene(false, false);
    for (render::Lighting lighting : {render::Lighting::Canopy, render::Lighting::Baseline}) {
        const Frame f = renderAovs(scene, aovSettings(lighting));
        const render::AovImages& a = f.image.aov;
        ASSERT_FALSE(a.empty());
        size_t onQuad = 0, off = 0;
        for (uint32_t y = 0; y < a.height; ++y)
            for (uint32_t x = 0; x < a.width; ++x) {
                glm::dvec3 o, d;
                pixelRay(f, scene, x, y, &o, &d);
                const double t = (2.0 - o.y) / d.y;  // the quad's plane y = 2
                const glm::dvec3 hit = o + t * d;
                // Pixels whose centre ray lands within a pixel's footprint of the edge are skipped.
                const double margin = 0.05;
                const bool inside = std::abs(hit.x) < 0.6 - margin && std::abs(hit.z) < 0.6 - margin;
                const bool outside = std::abs(hit.x) > 0.6 + margin || std::abs(hit.z) > 0.6 + margin;
                if (inside) {
                    ++onQuad;
                    ASSERT_EQ(a.surfaceClass(x, y), 1.f) << x << "," << y;
                    const glm::vec3 p = aovVec(a.position, a, x, y);
                    EXPECT_LT(glm::distance(glm::dvec3(p), hit), 2e-3) << x << "," << y;
                    const glm::vec3 n = aovVec(a.normal, a, x, y);
                    EXPECT_NEAR(n.y, 1.f, 1e-5f) << "the camera is above: the +Y side";
                    EXPECT_NEAR(a.v(x, y), 1.f, 1e-5f) << "nothing lies between the quad and the light";
                } else if (outside) {
                    ++off;
                    EXPECT_EQ(a.surfaceClass(x, y), 0.f) << x << "," << y;
                    EXPECT_EQ(a.v(x, y), 1.f);
                    EXPECT_EQ(aovVec(a.normal, a, x, y), glm::vec3(0.f));
                }
            }
        EXPECT_GT(onQuad, 200u);
        EXPECT_GT(off, 1000u);
    }
}

TEST(Aov, QuadBehindQuadMatchesTheRayCast) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = quadScene(true, true);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    for (render::Lighting lighting : {render::Lighting::Canopy, render::Lighting::Baseline}) {
        render::RenderSettings settings = aovSettings(lighting);
        settings.occluderShadows = true;  // Canopy: the board's depth map (the light map holds leaves only)
        const Frame f = renderAovs(scene, settings);
        const render::AovImages& a = f.image.aov;
        ASSERT_FALSE(a.empty());
        size_t underLeaf = 0, underBoard = 0, open = 0, boardPixels = 0;
        for (uint32_t y = 0; y < a.height; ++y)
            for (uint32_t x = 0; x < a.width; ++x) {
                const float cls = a.surfaceClass(x, y);
                if (cls == 2.f) ++boardPixels;
                if (cls != 3.f) continue;
                const glm::vec3 p = aovVec(a.position, a, x, y);
                EXPECT_NEAR(p.y, 0.f, 1e-4f) << "the ground is the plane y = 0";
                // The casters' shadow edges are blurred by the maps' texels: skip 0.1 around them.
                const auto nearEdge = [&](float cx, float cz, float h) {
                    return std::abs(std::max(std::abs(p.x - cx), std::abs(p.z - cz)) - h) < 0.1f;
                };
                if (nearEdge(0.f, 0.f, 0.6f) || nearEdge(2.f, 0.f, 0.5f)) continue;
                const double exact = casters->transmittance(glm::dvec3(p), {0, -1, 0}, 1e-4);
                const double expected = lighting == render::Lighting::Canopy || exact == 1.0 ? exact : 0.0;  // baseline: opaque casters
                EXPECT_NEAR(a.v(x, y), expected, 2e-3) << render::lightingName(lighting) << " at " << x << "," << y << " P " << p.x << "," << p.z;
                if (exact == 1.0) {
                    ++open;
                } else if (exact > 0.0) {
                    ++underLeaf;
                    EXPECT_NEAR(exact, kLeafAlpha, 1e-9);
                } else {
                    ++underBoard;
                }
            }
        EXPECT_GT(underLeaf, 20u) << "the leaf's shadow is in view";
        EXPECT_GT(underBoard, 10u) << "the board's shadow is in view";
        EXPECT_GT(open, 500u);
        EXPECT_GT(boardPixels, 10u) << "the board is class 2";
        // The yardstick the tools report: MAE per class, here near zero.
        const test::AovError e = test::aovError(planesOf(a), *casters, {0, -1, 0}, 1e-4);
        if (lighting == render::Lighting::Canopy) {
            EXPECT_GT(e.receiver.pixels, 1000u);
            EXPECT_LT(e.receiver.meanAbsolute, 0.02) << "only the texel-blurred shadow edges differ";
            EXPECT_LT(e.foliage.meanAbsolute, 1e-3) << "the leaf has nothing in front of it";
        }
    }
}

// ---- canopy render --aov ----
#ifdef CANOPY_RUNNER_PATH
#include <canopy/exr.h>

#include <nlohmann/json.hpp>

#include <filesystem>

TEST(Runner, AovFileHasEveryChannelAndItsDescription) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "aov.png").string(), exrPath = (dir / "aov.exr").string(), json = (dir / "aov.json").string();
    std::string err;
    ASSERT_EQ(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render -o " + png + " --aov " + exrPath +
                                   " --width 64 --height 48 --leaves 500 --light-dir 0,-2,0 --validation",
                               &err),
              0)
        << err;
    uint32_t w = 0, h = 0;
    std::vector<float> data;
    std::string error;
    const std::vector<std::string> channels{"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "class", "V0"};
    ASSERT_EQ(exr::readExrChannels(exrPath, channels, &w, &h, &data, &error), Result::Success) << error;
    ASSERT_EQ(w, 64u);
    ASSERT_EQ(h, 48u);
    size_t counts[4] = {}, shadowedGround = 0;
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        const float* px = &data[i * 8];
        const int cls = int(px[6]);
        ASSERT_TRUE(cls >= 0 && cls <= 3 && float(cls) == px[6]) << px[6];
        counts[cls]++;
        for (int k = 0; k < 8; ++k) ASSERT_TRUE(std::isfinite(px[k]));
        EXPECT_GE(px[7], 0.f);
        EXPECT_LE(px[7], 1.f);
        if (cls == 0) {
            EXPECT_EQ(px[7], 1.f);
        } else {
            EXPECT_NEAR(px[3] * px[3] + px[4] * px[4] + px[5] * px[5], 1.f, 1e-3f) << "unit normals";
        }
        if (cls == 3 && px[7] < 0.9f) ++shadowedGround;
    }
    EXPECT_GT(counts[0], 0u) << "sky";
    EXPECT_GT(counts[1], 100u) << "leaves";
    EXPECT_GT(counts[3], 100u) << "ground";
    EXPECT_GT(shadowedGround, 10u) << "the crown shadows the ground under it";
    const std::string text = test::readText(json);
    const auto doc = nlohmann::ordered_json::parse(text, nullptr, /*allow_exceptions*/ false);
    ASSERT_TRUE(doc.is_object()) << text;
    ASSERT_EQ(doc["lights"].size(), 1u) << text;
    const auto& sun = doc["lights"][0];  // its keys in this order, the colour the runner's default sun
    EXPECT_EQ(sun.dump(), R"({"type":"directional","direction":[0.0,-1.0,0.0],"color":[1.0,0.9599999785423279,0.8999999761581421],"channel":"V0"})")
        << text;
    EXPECT_EQ(sun["color"][1].get<float>(), 0.96f);
    ASSERT_TRUE(doc["leaf_transparency"].is_object() && !doc["leaf_transparency"].empty()) << text;
    EXPECT_EQ(doc["leaf_transparency"].begin().key(), "leaf") << text;
    EXPECT_FLOAT_EQ(doc["leaf_transparency"]["leaf"].get<float>(), 0.3f) << text;
    EXPECT_EQ(doc["model"], "stepped") << text;
    EXPECT_EQ(doc["image"], nlohmann::ordered_json({64, 48})) << text;
}

TEST(Runner, BadAovPathFailsWithoutWriting) {
    const std::filesystem::path dir = test::processTempDir();
    const std::string png = (dir / "bad.png").string();
    for (const std::string& aov : {(dir / "bad-aov.png").string(), (dir / "missing" / "aov.exr").string(), png}) {
        std::string err;
        EXPECT_NE(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render -o " + png + " --aov " + aov + " --width 8 --height 8", &err), 0);
        EXPECT_NE(err.find("--aov"), std::string::npos) << err;
        EXPECT_FALSE(std::filesystem::exists(png));
        EXPECT_FALSE(std::filesystem::exists(aov));
    }
}
#endif
