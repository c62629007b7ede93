// The host-side scene renderer and the `canopy` runner.
//  * Analytic pixels: a lit ground is albedo * (ambient + light * N.L); under an opaque occluder it
//    is albedo * ambient; an alpha-masked leaf shows the sky where its mask is 0.
//  * Render-time bake (scene_bake.h): one leaf's Eq. 3 ambient by hand, open and under a lid.
//  * Goldens (ctest/golden/): the default procedural tree with baseline lighting (8-bit PNG,
//    max abs 4/255 on at most 0.5% of pixels) and the hand-made test tree as linear float
//    (EXR, max abs 0.02 on at most 0.5%).
//  * The runner: default scene -> a PNG that is a tree on ground; bad input -> non-zero exit,
//    stderr names the file, nothing written.
#include <canopy/scene.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "image_diff.h"
#include "image_io.h"
#include "json_text.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

using test::quadPrimitive;

scene::Scene groundScene(bool withOccluder) {
    scene::Scene s;
    scene::Material ground;
    ground.name = "ground";
    ground.baseColor = glm::vec4(0.5f, 0.4f, 0.3f, 1.f);
    scene::Material board;
    board.name = "board";
    board.baseColor = glm::vec4(0.2f, 0.2f, 0.2f, 1.f);
    s.materials = {ground, board};
    s.primitives.push_back(quadPrimitive("ground", scene::SurfaceClass::Receiver, 0, {-4, 0, 4}, {8, 0, 0}, {0, 0, -8}));
    if (withOccluder)
        s.primitives.push_back(quadPrimitive("board", scene::SurfaceClass::Occluder, 1, {-0.6f, 2, 0.6f}, {1.2f, 0, 0}, {0, 0, -1.2f}));
    return s;
}

glm::vec3 pixel(const render::RenderedImage& img, uint32_t x, uint32_t y) {
    const float* p = &img.rgba[(size_t(y) * img.width + x) * 4];
    return {p[0], p[1], p[2]};
}

void expectNear(glm::vec3 actual, glm::vec3 expected, float tol, const char* what) {
    EXPECT_NEAR(actual.r, expected.r, tol) << what;
    EXPECT_NEAR(actual.g, expected.g, tol) << what;
    EXPECT_NEAR(actual.b, expected.b, tol) << what;
}

// The baseline renderer at this image and shadow-map size, everything else the defaults.
render::RenderSettings baseline(uint32_t width, uint32_t height, uint32_t shadowMapSize) {
    render::RenderSettings s;
    s.lighting = render::Lighting::Baseline;  // the product default is Canopy
    s.width = width, s.height = height;
    s.shadowMapSize = shadowMapSize;
    return s;
}

render::RenderSettings groundSettings() {
    render::RenderSettings s = baseline(64, 48, 256);
    s.lightDirection = glm::vec3(0, -1, 0);
    s.cameraPosition = glm::vec3(5, 3, 0);  // slanted: the board does not hide the ground's centre
    s.cameraTarget = glm::vec3(0, 0, 0);
    return s;
}

render::RenderedImage renderOrFail(const scene::Scene& scene, const render::RenderSettings& settings) {
    render::RenderedImage img;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, settings, &img, nullptr, &error)) << error;
    return img;
}

}  // namespace

TEST(Baseline, LitGroundIsLambert) {
    CANOPY_REQUIRE_DEVICE();
    render::RenderSettings s = groundSettings();
    const scene::Scene scene = groundScene(false);
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    // Centre pixel = the target point on the ground; light straight down: N.L = 1.
    render::RenderedImage img = renderOrFail(scene, s);
    ASSERT_EQ(img.rgba.size(), size_t(64 * 48 * 4));
    expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + s.lightColor), 2e-3f, "complete");
    // 60 degrees off the normal: N.L = 0.5.
    s.lightDirection = glm::vec3(std::sin(glm::radians(60.f)), -std::cos(glm::radians(60.f)), 0);
    img = renderOrFail(scene, s);
    expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + 0.5f * s.lightColor), 2e-3f, "60 degrees");
    s.terms = render::Terms::Ambient;
    img = renderOrFail(scene, s);
    expectNear(pixel(img, 32, 24), albedo * s.ambientColor, 2e-3f, "ambient only");
    s.terms = render::Terms::None;
    img = renderOrFail(scene, s);
    expectNear(pixel(img, 32, 24), albedo, 2e-3f, "none = albedo");
    // The corner pixel (top left) sees the sky: background, alpha 0.
    expectNear(pixel(img, 0, 0), s.background, 1e-6f, "sky");
    EXPECT_EQ(img.rgba[3], 0.f);
}

TEST(Baseline, OpaqueOccluderShadowsTheGround) {
    CANOPY_REQUIRE_DEVICE();
    const render::RenderSettings s = groundSettings();
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    for (bool pcf : {false, true}) {
        render::RenderSettings settings = s;
        settings.pcf = pcf;
        const render::RenderedImage img = renderOrFail(groundScene(true), settings);
        ASSERT_FALSE(img.rgba.empty());
        // The board (1.2 x 1.2 at y = 2) shadows the ground's centre: ambient only.
        expectNear(pixel(img, 32, 24), albedo * s.ambientColor, 2e-3f, pcf ? "shadowed, PCF" : "shadowed");
    }
}

// ---- material fidelity (issue "bring your own tree"): normal maps, texture transform, uv sets ----
namespace {

scene::Texture solidTexture(std::vector<uint8_t> rgba, uint32_t width) {
    scene::Texture t;
    t.name = "test texture";
    t.width = width;
    t.height = 1;
    t.rgba = std::move(rgba);
    return t;
}

}  // namespace

// A 1x1 normal map holding the tangent-space normal (sin a, 0, cos a) tilts the ground's normal by a
// towards its tangent (+X, where u grows): with the light straight down the Lambert term is the
// tilted normal's y, computed here from the 8-bit texel the way glTF defines it (2 c / 255 - 1, xy
// times the scale, T x + B y + N z normalised; T = +X, B = +Z where v grows, N = +Y). An sRGB upload
// of the map (0.86 instead of 0.87 for x), a missing tangent frame or an ignored scale all fail.
TEST(Materials, NormalMapTiltsTheLambertTerm) {
    CANOPY_REQUIRE_DEVICE();
    const render::RenderSettings s = groundSettings();
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    const float a = glm::radians(60.f);
    const uint8_t texel[3] = {uint8_t(std::lround((0.5f + 0.5f * std::sin(a)) * 255.f)), 128,
                              uint8_t(std::lround((0.5f + 0.5f * std::cos(a)) * 255.f))};
    for (float scale : {1.f, 0.5f, 0.f}) {
        SCOPED_TRACE(testing::Message() << "normal scale " << scale);
        scene::Scene scene = groundScene(false);
        scene.textures.push_back(solidTexture({texel[0], texel[1], texel[2], 255}, 1));
        scene.materials[0].normalTexture = 0;
        scene.materials[0].normalScale = scale;
        render::RenderStats stats;
        render::RenderedImage img;
        std::string error;
        ASSERT_TRUE(render::renderScene(*test::testHost(), scene, s, &img, &stats, &error)) << error;
        const glm::vec3 m(scale * (2.f * texel[0] / 255.f - 1.f), scale * (2.f * texel[1] / 255.f - 1.f), 2.f * texel[2] / 255.f - 1.f);
        const float nDotL = glm::normalize(glm::vec3(1, 0, 0) * m.x + glm::vec3(0, 0, 1) * m.y + glm::vec3(0, 1, 0) * m.z).y;
        expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + nDotL * s.lightColor), 2e-3f, "tilted Lambert");
        ASSERT_TRUE(stats.features.find("normal_maps"));
        EXPECT_TRUE(stats.features.find("normal_maps")->enabled);
        if (scale == 1.f) {
            EXPECT_NEAR(nDotL, 0.5f, 0.01f);
        }
    }
    // Without the normal map: the flat ground, and no normal-map code or tangents.
    render::RenderStats flat;
    render::RenderedImage img;
    std::string error;
    ASSERT_TRUE(render::renderScene(*test::testHost(), groundScene(false), s, &img, &flat, &error)) << error;
    expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + s.lightColor), 2e-3f, "flat");
    EXPECT_FALSE(flat.features.find("normal_maps")->enabled);
    EXPECT_NE(test::compactJson(render::featuresJson(flat.features)).find("\"normal_maps\":0,\"light_count\""), std::string::npos);
}

// A 4x1 texture, red red | green green, on the ground whose centre is at uv (0.5, 0.5), on the
// edge between the colours: KHR_texture_transform's offset of +0.25 in u reads between the two green
// texels (green whatever the filter), -0.25 between the red ones; TEXCOORD_1 shifted by +0.25 with
// texCoord 1 reads green too. The image's centre pixel looks at a point 8 cm (0.011 in u) off the
// ground's centre, so the untransformed read is half and half within 0.06.
TEST(Materials, TextureTransformAndUvSetPickTheTexel) {
    CANOPY_REQUIRE_DEVICE();
    const render::RenderSettings s = groundSettings();
    const glm::vec3 red(1, 0, 0), green(0, 1, 0);
    const auto render = [&](const scene::Scene& scene) { return pixel(renderOrFail(scene, s), 32, 24); };
    const auto texturedGround = [&](glm::vec2 offset) {
        scene::Scene scene = groundScene(false);
        scene.textures.push_back(solidTexture({255, 0, 0, 255, 255, 0, 0, 255, 0, 255, 0, 255, 0, 255, 0, 255}, 4));
        scene.materials[0].baseColor = glm::vec4(1.f);
        scene.materials[0].baseColorTexture = 0;
        scene.materials[0].baseColorTransform.offset = offset;
        scene.materials[0].baseColorTransform.present = offset != glm::vec2(0.f);
        return scene;
    };
    const glm::vec3 light = s.ambientColor + s.lightColor;
    expectNear(render(texturedGround({0.25f, 0.f})), green * light, 2e-3f, "offset +0.25: green");
    expectNear(render(texturedGround({-0.25f, 0.f})), red * light, 2e-3f, "offset -0.25: red");
    expectNear(render(texturedGround({0.f, 0.f})), 0.5f * (red + green) * light, 0.06f * light.r, "no transform: on the edge");
    scene::Scene second = texturedGround({0.f, 0.f});
    for (const glm::vec2& uv : second.primitives[0].texcoords) second.primitives[0].texcoords1.push_back(uv + glm::vec2(0.25f, 0.f));
    second.materials[0].baseColorTexCoord = 1;
    expectNear(render(second), green * light, 2e-3f, "TEXCOORD_1");
}

TEST(Baseline, AlphaMaskCutsLeavesInTheImageAndTheShadow) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = groundScene(false);
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColorTexture = 0;
    leaf.alphaMode = scene::AlphaMode::Mask;
    leaf.doubleSided = true;
    scene.materials.push_back(leaf);
    scene::Texture tex;  // 4x1: alpha 0 on the left half (u < 0.5), opaque green on the right
    tex.width = 4;
    tex.height = 1;
    tex.rgba = {0, 255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 255, 0, 255, 0, 255};
    scene.textures.push_back(tex);
    // A horizontal leaf at y = 2 over x in [-1, 1]: its opaque half (x > 0) shadows the ground.
    scene::Primitive p = quadPrimitive("leaf", scene::SurfaceClass::Foliage, 2, {-1, 2, 1}, {2, 0, 0}, {0, 0, -2});
    p.leafIds.assign(4, 1);
    scene.primitives.push_back(p);
    scene.leaves.push_back({1, 0, 2, 0.3f});

    render::RenderSettings s = baseline(64, 64, 256);
    s.pcf = false;
    s.lightDirection = glm::vec3(0, -1, 0);
    s.cameraPosition = glm::vec3(0, 10, 0.001f);  // straight down onto the leaf
    s.cameraTarget = glm::vec3(0, 0, 0);
    s.fovYDegrees = 30.f;
    const render::RenderedImage img = renderOrFail(scene, s);
    ASSERT_FALSE(img.rgba.empty());
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    // Find the columns of x = -0.5 and x = +0.5 on the image's middle row: which column is which
    // depends on the up vector; identify by colour instead: one side must be the lit leaf colour
    // (green), the other the ground seen through the hole, lit (not shadowed).
    const glm::vec3 a = pixel(img, 20, 32), b = pixel(img, 44, 32);
    const glm::vec3 leafColor = glm::vec3(0, 1, 0) * (s.ambientColor + s.lightColor);
    const glm::vec3 litGround = albedo * (s.ambientColor + s.lightColor);
    const bool aIsLeaf = a.g > a.r * 2.f;
    const glm::vec3 leafPixel = aIsLeaf ? a : b, holePixel = aIsLeaf ? b : a;
    expectNear(leafPixel, leafColor, 5e-3f, "opaque half of the leaf");
    expectNear(holePixel, litGround, 5e-3f, "ground through the masked half (lit: the mask holes the shadow too)");
}

TEST(Baseline, RefusesBadSettingsAndEmptyScenes) {
    CANOPY_REQUIRE_DEVICE();
    render::RenderedImage img;
    std::string error;
    render::RenderSettings s;
    s.lighting = render::Lighting::Baseline;  // the product default is Canopy
    s.width = 0;
    EXPECT_FALSE(render::renderScene(*test::testHost(), groundScene(false), s, &img, nullptr, &error));
    EXPECT_NE(error.find("image size"), std::string::npos) << error;
    s = {};
    s.lighting = render::Lighting::Baseline;
    s.lightDirection = glm::vec3(0.f);
    EXPECT_FALSE(render::renderScene(*test::testHost(), groundScene(false), s, &img, nullptr, &error));
    EXPECT_NE(error.find("light direction"), std::string::npos) << error;
    s = {};
    s.lighting = render::Lighting::Baseline;
    EXPECT_FALSE(render::renderScene(*test::testHost(), scene::Scene{}, s, &img, nullptr, &error));
    EXPECT_NE(error.find("no triangles"), std::string::npos) << error;
    scene::Scene bad = groundScene(false);
    bad.primitives[0].indices[1] = 99;
    EXPECT_FALSE(render::renderScene(*test::testHost(), bad, s, &img, nullptr, &error));
    EXPECT_NE(error.find("ground"), std::string::npos) << error;
}

// Issue 12, framing: a trunk classified as a receiver (only the leaves matched a foliage name)
// must stay in the default view: its foot, at y = 0 under the crown, projects inside the image.
TEST(Camera, DefaultFramingKeepsAReceiverTrunkInView) {
    scene::Scene tree = test::makeTestTree(300, 7, /*ground*/ true);
    ASSERT_EQ(tree.primitives[0].name, "trunk");
    tree.primitives[0].surface = scene::SurfaceClass::Receiver;
    const float aspect = 4.f / 3.f;
    const render::Camera camera = render::defaultCamera(tree, aspect);
    glm::vec3 lo, hi;
    ASSERT_TRUE(render::sceneBounds(tree, &lo, &hi));
    const glm::mat4 viewProj = render::cameraViewProj(camera, aspect, lo, hi);
    size_t foot = 0;
    for (const glm::vec3& p : tree.primitives[0].positions) {
        if (p.y > 1e-6f) continue;
        ++foot;
        const glm::vec4 clip = viewProj * glm::vec4(p, 1.f);
        ASSERT_GT(clip.w, 0.f);
        EXPECT_LE(std::abs(clip.x / clip.w), 1.f) << p.x << " " << p.y << " " << p.z;
        EXPECT_LE(std::abs(clip.y / clip.w), 1.f) << p.x << " " << p.y << " " << p.z;
    }
    EXPECT_EQ(foot, 8u);
    // The ground adds only the patch under the tree: the 10x10 plane's corners stay out of the frame
    // bounds (the tree would otherwise be a speck).
    glm::vec3 frameLo, frameHi;
    ASSERT_TRUE(render::framingBounds(tree, &frameLo, &frameHi));
    EXPECT_GT(frameLo.x, -2.5f);
    EXPECT_LT(frameHi.z, 2.5f);
    EXPECT_EQ(frameLo.y, 0.f);
}

// One SceneRenderer, several frames under a moving light: each frame equals the image a fresh
// renderer makes for that light (per-frame setLight, light fit and uniforms; nothing stale), and
// the light pass rasterises once per frame.
TEST(SceneRenderer, MovingLightReusesOneRenderer) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(120, 5, true);
    render::RenderSettings s;
    s.width = 80;
    s.height = 60;
    s.lightMapSize = 128;
    s.shadowMapSize = 256;
    s.occluderShadows = true;  // the depth map's fit moves with the light too
    std::string error;
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(*test::testHost(), tree, s, &error);
    ASSERT_TRUE(renderer) << error;
    render::FrameParams frame;
    ASSERT_TRUE(renderer->frameFromSettings(&frame, &error)) << error;
    const glm::vec3 lights[3] = {{-0.45f, -1.f, -0.35f}, {0.6f, -0.8f, 0.1f}, {-0.45f, -1.f, -0.35f}};
    render::RenderedImage images[3];
    render::FrameTiming timing;
    for (int i = 0; i < 3; ++i) {
        frame.lightDirection = lights[i];
        frame.timed = i == 1;  // a timed frame between untimed ones (timestamps only where asked)
        ASSERT_TRUE(renderer->renderFrame(frame, &images[i], &timing, &error)) << error;
    }
    EXPECT_GT(timing.lightPassNs, 0.0);
    EXPECT_GT(timing.mainPassNs, 0.0);
    EXPECT_EQ(renderer->featureReport().lightPassRasters, 3u);
    EXPECT_TRUE(renderer->featureReport().canopyContext);
    for (int i = 0; i < 3; ++i) {
        render::RenderSettings fresh = s;
        fresh.lightDirection = lights[i];
        const render::RenderedImage expected = renderOrFail(tree, fresh);
        EXPECT_TRUE(images[i].rgba == expected.rgba) << "frame " << i;
    }
    size_t differing = 0;
    for (size_t i = 0; i < images[0].rgba.size(); ++i) differing += images[0].rgba[i] != images[1].rgba[i];
    EXPECT_GT(differing, images[0].rgba.size() / 20) << "the light moved: the pictures must differ";
}

TEST(Tonemap, ClampAndSrgbOetf) {
    const std::vector<float> linear = {0.f, 0.0031308f, 0.5f, 1.f, 2.f, -1.f, NAN, 0.f, 0.2159f, 1.f, 1.f, 1.f};
    const std::vector<uint8_t> out = render::tonemapToSrgb8(linear);
    EXPECT_EQ(out[0], 0);
    EXPECT_EQ(out[1], 10);    // 12.92 * 0.0031308 * 255 = 10.3
    EXPECT_EQ(out[2], 188);   // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 187.5 -> 188
    EXPECT_EQ(out[3], 255);   // alpha is always opaque
    EXPECT_EQ(out[4], 255);   // clamped
    EXPECT_EQ(out[5], 0);     // negative clamped
    EXPECT_EQ(out[6], 0);     // NaN -> black
    EXPECT_EQ(out[8], 128);   // linear 0.2159 is sRGB 0.50208 -> 128.03
}

TEST(Golden, DefaultTreeBaseline) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = scene::makeProceduralTree();
    const render::RenderedImage img = renderOrFail(tree, baseline(160, 120, 1024));
    ASSERT_EQ(img.rgba8.size(), size_t(160 * 120 * 4));
    EXPECT_TRUE(test::compareToGolden("baseline_default_tree", 160, 120, img.rgba8.data(), {4.0, 0.005}));
}

TEST(Golden, TestTreeBaselineFloat) {
    CANOPY_REQUIRE_DEVICE();
    const render::RenderedImage img = renderOrFail(test::makeTestTree(), baseline(96, 72, 512));
    ASSERT_EQ(img.rgba.size(), size_t(96 * 72 * 4));
    EXPECT_TRUE(test::compareToGolden("baseline_test_tree", 96, 72, img.rgba.data(), {0.02, 0.005}));
}

// ---- Canopy lighting ----
TEST(Canopy, OneLeafLayerPassesItsTransparencyToTheGround) {
    CANOPY_REQUIRE_DEVICE();
    // A horizontal opaque-masked leaf of transparency 0.3 over the ground's centre, light straight
    // down. The light map holds W = 1 - 0.3 = 0.7 there and the ground lies behind the foliage
    // (fraction 1), so its visibility is 0.3^(0.7 / 0.7) = 0.3.
    scene::Scene scene = groundScene(false);
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(0.1f, 0.6f, 0.1f, 1.f);
    leaf.doubleSided = true;
    leaf.transparency = 0.3f;
    scene.materials.push_back(leaf);
    scene::Primitive p = quadPrimitive("leaf", scene::SurfaceClass::Foliage, 2, {-0.6f, 2, 0.6f}, {1.2f, 0, 0}, {0, 0, -1.2f});
    p.leafIds.assign(4, 1);
    scene.primitives.push_back(p);
    scene.leaves.push_back({1, 0, 2, 0.3f});
    render::RenderSettings s = groundSettings();
    s.lighting = render::Lighting::Canopy;
    s.leafModel = render::LeafModel::Paper;  // the paper's leaf passes alpha straight (test_leaf: the physical one)
    s.lightMapSize = 64;
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    for (render::Model model : {render::Model::Paper, render::Model::Transmittance, render::Model::Stepped}) {
        s.model = model;  // behind one leaf the receiver term is the same in every model
        const render::RenderedImage img = renderOrFail(scene, s);
        ASSERT_FALSE(img.rgba.empty());
        expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + 0.3f * s.lightColor), 3e-3f, "ground under one leaf");
        // Far from the leaf the ground is fully lit.
        expectNear(pixel(img, 32, 40), albedo * (s.ambientColor + s.lightColor), 3e-3f, "open ground");
    }
}

// docs/features.md: a scene without foliage renders lit normally, with no Canopy object at all.
TEST(Canopy, RendersASceneWithoutFoliageLitNormally) {
    CANOPY_REQUIRE_DEVICE();
    render::RenderSettings s = groundSettings();
    s.lighting = render::Lighting::Canopy;
    const glm::vec3 albedo(0.5f, 0.4f, 0.3f);
    render::RenderedImage img;
    render::RenderStats stats;
    std::string error;
    ASSERT_TRUE(render::renderScene(*test::testHost(), groundScene(true), s, &img, &stats, &error)) << error;
    // The board is an occluder but without foliage (and without occluderShadows) nothing casts.
    expectNear(pixel(img, 32, 24), albedo * (s.ambientColor + s.lightColor), 2e-3f, "unshadowed ground");
    EXPECT_FALSE(stats.features.canopyContext);
}

// Fig. 3 of the paper: no illumination / ambient only / complete; Fig. 4: the receiver shadow.
TEST(Golden, CanopyFig3PanelsAndReceiverShadow) {
    CANOPY_REQUIRE_DEVICE();
    scene::ProceduralTreeParams params;
    params.leafCount = 1500;
    scene::Scene tree = scene::makeProceduralTree(params);
    // As `canopy render` does: the render-time bake fills the Eq. 3 ambient the panels show.
    std::string error;
    ASSERT_TRUE(render::bakeSceneInPlace(*test::testHost(), tree, {}, nullptr, &error)) << error;
    ASSERT_TRUE(tree.hasBakedAmbient());
    render::RenderSettings s;  // the defaults: Canopy lighting, stepped model
    // The paper's figures with the paper's leaf (Eq. 6, the light map's straight alpha); the physical
    // leaf's shading is checked against analytic answers (test_leaf), not against a golden.
    s.leafModel = render::LeafModel::Paper;
    s.width = 160;
    s.height = 120;
    s.shadowMapSize = 512;
    s.lightMapSize = 256;
    ASSERT_EQ(s.lighting, render::Lighting::Canopy);
    ASSERT_EQ(s.model, render::Model::Stepped);
    const std::pair<render::Terms, const char*> panels[3] = {{render::Terms::None, "canopy_fig3_none"},
                                                             {render::Terms::Ambient, "canopy_fig3_ambient"},
                                                             {render::Terms::Complete, "canopy_fig3_complete"}};
    for (const auto& [terms, name] : panels) {
        s.terms = terms;
        const render::RenderedImage img = renderOrFail(tree, s);
        ASSERT_EQ(img.rgba8.size(), size_t(160 * 120 * 4));
        EXPECT_TRUE(test::compareToGolden(name, 160, 120, img.rgba8.data(), {4.0, 0.005}));
    }
    // Looking down at the ground beside the tree, light from the side: the foliage shadow.
    s.terms = render::Terms::Complete;
    s.model = render::Model::Stepped;
    s.lightDirection = glm::vec3(-0.6f, -0.8f, 0.f);
    s.cameraPosition = glm::vec3(-5.f, 9.f, 0.01f);
    s.cameraTarget = glm::vec3(-3.f, 0.f, 0.f);
    const render::RenderedImage img = renderOrFail(tree, s);
    ASSERT_EQ(img.rgba8.size(), size_t(160 * 120 * 4));
    EXPECT_TRUE(test::compareToGolden("canopy_fig4_receiver_shadow", 160, 120, img.rgba8.data(), {4.0, 0.005}));
}

// ---- render-time bake (scene_bake.h) against Eq. 3 by hand ----
namespace {
// One horizontal leaf quad (transparency 0.3, base colour C) at y = 2, optionally under an opaque
// occluder board at y = 2.5 that hides its upper (front, +Y) side from every bake view that sees it.
scene::Scene oneLeafScene(bool board) {
    scene::Scene scene;
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(0.2f, 0.6f, 0.1f, 1.f);
    leaf.transparency = 0.3f;
    scene::Material wood;
    wood.name = "board";
    scene.materials = {leaf, wood};
    scene::Primitive p = quadPrimitive("leaf", scene::SurfaceClass::Foliage, 0, {-0.5f, 2, 0.5f}, {1, 0, 0}, {0, 0, -1});
    p.leafIds.assign(4, 1);
    scene.primitives.push_back(p);
    scene.leaves.push_back({0, 0, 2, 0.3f});
    if (board) {
        // Much wider than the leaf, closed on the sides down to below the leaf: a lid.
        scene.primitives.push_back(quadPrimitive("board", scene::SurfaceClass::Occluder, 1, {-3, 2.5f, 3}, {6, 0, 0}, {0, 0, -6}));
        scene.primitives.push_back(quadPrimitive("side1", scene::SurfaceClass::Occluder, 1, {-3, 1.9f, 3}, {6, 0, 0}, {0, 0.6f, 0}));
        scene.primitives.push_back(quadPrimitive("side2", scene::SurfaceClass::Occluder, 1, {3, 1.9f, -3}, {-6, 0, 0}, {0, 0.6f, 0}));
        scene.primitives.push_back(quadPrimitive("side3", scene::SurfaceClass::Occluder, 1, {3, 1.9f, 3}, {0, 0, -6}, {0, 0.6f, 0}));
        scene.primitives.push_back(quadPrimitive("side4", scene::SurfaceClass::Occluder, 1, {-3, 1.9f, -3}, {0, 0, 6}, {0, 0.6f, 0}));
    }
    return scene;
}
}  // namespace

TEST(SceneBake, UnoccludedLeafGetsBothSidesOfEq3) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = oneLeafScene(false);
    render::SceneBakeSettings bake;
    bake.resolution = 64;
    bake.ambientColor = glm::dvec3(0.5, 0.4, 0.3);
    std::string error;
    ASSERT_TRUE(render::bakeSceneInPlace(*test::testHost(), scene, bake, nullptr, &error)) << error;
    ASSERT_TRUE(scene.hasBakedAmbient());
    // Nothing occludes: V = V0 on both sides, A = C I (1 + alpha) front and back (C = base colour).
    const glm::vec3 expected = glm::vec3(0.2f, 0.6f, 0.1f) * glm::vec3(0.5f, 0.4f, 0.3f) * 1.3f;
    for (int v = 0; v < 4; ++v) {
        expectNear(scene.primitives[0].ambientFront[v], expected, 0.03f * 0.6f, "front");
        expectNear(scene.primitives[0].ambientBack[v], expected, 0.03f * 0.6f, "back");
    }
}

TEST(SceneBake, LidHidesTheFrontSide) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = oneLeafScene(true);
    render::SceneBakeSettings bake;
    bake.resolution = 256;  // the cube spans the 6-unit lid: the leaf is ~43 texels wide
    bake.ambientColor = glm::dvec3(1.0);
    std::string error;
    ASSERT_TRUE(render::bakeSceneInPlace(*test::testHost(), scene, bake, nullptr, &error)) << error;
    // Front (+Y) unseen: A_front = alpha C I' (V'/V0') = 0.3 C; back fully seen from -Y but the
    // front term is 0: A_back = C I (1) + alpha C I (0) = C.
    const glm::vec3 c(0.2f, 0.6f, 0.1f);
    expectNear(scene.primitives[0].ambientFront[0], 0.3f * c, 0.012f, "front under the lid");
    expectNear(scene.primitives[0].ambientBack[0], c, 0.03f, "open back");
    EXPECT_EQ(scene.primitives[0].visibility[0].x, 0.f);
    EXPECT_GT(scene.primitives[0].visibility[0].y, 0.f);
}

TEST(SceneBake, RefusesBadInputAndLeavesTheSceneAlone) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene scene = groundScene(true);  // no foliage
    std::string error;
    EXPECT_FALSE(render::bakeSceneInPlace(*test::testHost(), scene, {}, nullptr, &error));
    EXPECT_NE(error.find("foliage"), std::string::npos) << error;
    scene = oneLeafScene(false);
    render::SceneBakeSettings bake;
    bake.resolution = 8;
    EXPECT_FALSE(render::bakeSceneInPlace(*test::testHost(), scene, bake, nullptr, &error));
    EXPECT_NE(error.find("resolution"), std::string::npos) << error;
    EXPECT_FALSE(scene.hasBakedAmbient());
}

// ---- the runner ----
#ifdef CANOPY_RUNNER_PATH
namespace {

struct RunResult {
    int exitCode = -1;
    std::string stderrText;
};

std::string outDir() {
    const std::string dir = test::env("CANOPY_TEST_OUTPUT_DIR", "test-output") + "/runner";
    std::filesystem::create_directories(dir);
    return dir;
}

RunResult runCanopy(const std::string& args) {
    RunResult r;
    r.exitCode = test::runCommand(std::string(CANOPY_RUNNER_PATH) + " " + args, &r.stderrText);
    return r;
}

}  // namespace

TEST(Runner, DefaultSceneRendersATreeOnGround) {
    CANOPY_REQUIRE_DEVICE();
    const std::string out = outDir() + "/default.png";
    std::filesystem::remove(out);
    const RunResult r = runCanopy("render -o " + out + " --width 96 --height 72 --shadow-map-size 512 --validation");
    ASSERT_EQ(r.exitCode, 0) << r.stderrText;
    EXPECT_EQ(r.stderrText.find("nan"), std::string::npos) << r.stderrText;
    EXPECT_NE(r.stderrText.find("leaves"), std::string::npos) << r.stderrText;
    uint32_t w = 0, h = 0;
    std::vector<uint8_t> rgba;
    std::string error;
    ASSERT_TRUE(image::readPng(out, &w, &h, &rgba, &error)) << error;
    EXPECT_EQ(w, 96u);
    EXPECT_EQ(h, 72u);
    // A tree on ground: green leaf pixels, sky pixels, and grey-brown ground pixels all present.
    size_t green = 0, sky = 0, ground = 0;
    for (size_t i = 0; i < rgba.size(); i += 4) {
        const int r8 = rgba[i], g8 = rgba[i + 1], b8 = rgba[i + 2];
        if (g8 > r8 + 20 && g8 > b8 + 20) ++green;
        else if (b8 > r8 + 30) ++sky;
        else if (r8 >= b8 && std::abs(r8 - g8) < 30) ++ground;
    }
    const size_t pixels = size_t(w) * h;
    EXPECT_GT(green, pixels / 20) << "leaf pixels";
    EXPECT_GT(sky, pixels / 20) << "sky pixels";
    EXPECT_GT(ground, pixels / 20) << "ground pixels";
}

// Issue 3: `canopy render --terms ambient` of the default tree bakes Eq. 3 at render time; the
// image is diffed against a golden, and must differ from the unbaked (constant ambient) render.
TEST(Runner, AmbientOnlyDefaultTreeWithRenderTimeBake) {
    CANOPY_REQUIRE_DEVICE();
    const std::string baked = outDir() + "/ambient-baked.png", flat = outDir() + "/ambient-flat.png";
    // The paper's leaf: the golden shows the Eq. 3 bake on the paper's receivers (the physical leaf's
    // ground also loses the sky the crown hides, test_leaf and docs/picture.md).
    RunResult r = runCanopy("render -o " + baked + " --width 160 --height 120 --terms ambient --leaf-model paper --validation");
    ASSERT_EQ(r.exitCode, 0) << r.stderrText;
    EXPECT_NE(r.stderrText.find("baked ambient of 4000 leaves"), std::string::npos) << r.stderrText;
    r = runCanopy("render -o " + flat + " --width 160 --height 120 --terms ambient --no-bake --leaf-model paper");
    ASSERT_EQ(r.exitCode, 0) << r.stderrText;
    uint32_t w = 0, h = 0, w2 = 0, h2 = 0;
    std::vector<uint8_t> a, b;
    std::string error;
    ASSERT_TRUE(image::readPng(baked, &w, &h, &a, &error)) << error;
    ASSERT_TRUE(image::readPng(flat, &w2, &h2, &b, &error)) << error;
    ASSERT_EQ(w, 160u);
    ASSERT_EQ(h, 120u);
    EXPECT_TRUE(test::compareToGolden("canopy_default_tree_ambient_baked", w, h, a.data(), {4.0, 0.005}));
    size_t differing = 0;
    for (size_t i = 0; i < a.size(); i += 4) differing += std::abs(int(a[i + 1]) - int(b[i + 1])) > 8;
    EXPECT_GT(differing, size_t(w) * h / 20) << "the bake changed too few pixels";
}

TEST(Runner, CanopyLightingDumpsTheLightMap) {
    CANOPY_REQUIRE_DEVICE();
    const std::string out = outDir() + "/canopy.exr", lm = outDir() + "/lm.exr", json = outDir() + "/lm.json";
    for (const std::string& f : {out, lm, json}) std::filesystem::remove(f);
    // The raw contents are checked: the float encoding pinned (16-bit ones round Zn and Zf a step apart).
    const RunResult r = runCanopy("render -o " + out + " --width 64 --height 48 --lighting canopy --light-map-size 64 "
                                  "--leaves 500 --light-map-encoding rgba32f --dump-light-map " + lm + " --validation");
    ASSERT_EQ(r.exitCode, 0) << r.stderrText;
    uint32_t w = 0, h = 0;
    std::vector<float> map;
    std::string error;
    ASSERT_TRUE(image::readExr(lm, &w, &h, &map, &error)) << error;
    EXPECT_EQ(w, 64u);
    EXPECT_EQ(h, 64u);
    // Some texels saw foliage (Zn <= Zf, count > 0), and empty ones decode to Zn = 1 > Zf = 0.
    size_t covered = 0;
    for (size_t i = 0; i < map.size(); i += 4)
        if (map[i + 2] > 0.f) {
            ++covered;
            EXPECT_LE(map[i], map[i + 1] + 1e-6f);
        }
    EXPECT_GT(covered, size_t(64 * 64 / 10));
    const std::string text = test::readText(json);
    const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions*/ false);
    ASSERT_TRUE(doc.is_object()) << text;
    EXPECT_EQ(doc["world_to_light"].size(), 16u) << text;
    EXPECT_EQ(doc["size"], nlohmann::json({64, 64})) << text;
    EXPECT_EQ(text.find("nan"), std::string::npos);
}

TEST(Runner, BadInputFailsWithoutWritingOutput) {
    CANOPY_REQUIRE_DEVICE();
    const std::string out = outDir() + "/bad.png";
    std::filesystem::remove(out);
    RunResult r = runCanopy("render " + outDir() + "/does-not-exist.glb -o " + out);
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.stderrText.find("does-not-exist.glb"), std::string::npos) << r.stderrText;
    r = runCanopy("render -o " + outDir() + "/bad.jpg");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.stderrText.find("bad.jpg"), std::string::npos) << r.stderrText;
    EXPECT_FALSE(std::filesystem::exists(outDir() + "/bad.jpg"));
    r = runCanopy("render -o " + out + " --light-dir 1,nan,0");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.stderrText.find("--light-dir"), std::string::npos) << r.stderrText;
    r = runCanopy("render -o " + out + " --camera-pos 1,2");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.stderrText.find("--camera-pos"), std::string::npos) << r.stderrText;
    r = runCanopy("render -o " + out + " --width 0");
    EXPECT_NE(r.exitCode, 0);
    r = runCanopy("render -o " + out + " --terms sideways");
    EXPECT_NE(r.exitCode, 0);
    // --light-map-size takes the module's range (kMinLightMapSize..kMaxLightMapSize), no other.
    for (uint32_t size : {canopy::kMinLightMapSize - 1, canopy::kMaxLightMapSize + 1}) {
        r = runCanopy("render -o " + out + " --light-map-size " + std::to_string(size));
        EXPECT_NE(r.exitCode, 0) << size;
        EXPECT_NE(r.stderrText.find("--light-map-size"), std::string::npos) << r.stderrText;
    }
    EXPECT_FALSE(std::filesystem::exists(out));
    const std::string smallest = outDir() + "/smallest-map.png";
    r = runCanopy("render -o " + smallest + " --width 32 --height 24 --leaves 200 --bake-resolution 16 --light-map-size " +
                  std::to_string(canopy::kMinLightMapSize));
    EXPECT_EQ(r.exitCode, 0) << r.stderrText;
    EXPECT_TRUE(std::filesystem::exists(smallest));
    r = runCanopy("--help");
    EXPECT_EQ(r.exitCode, 0);
    r = runCanopy("render --help > " + outDir() + "/help.txt");
    EXPECT_EQ(r.exitCode, 0);
    const std::string help = test::readText(outDir() + "/help.txt");
    for (const char* option : {"--camera-pos", "--lighting", "--terms", "--model", "--dump-light-map", "--foliage"})
        EXPECT_NE(help.find(option), std::string::npos) << option;
}

TEST(Runner, TruncatedGlbAndFoliagelessSceneFail) {
    CANOPY_REQUIRE_DEVICE();
    const std::string out = outDir() + "/gltf.png";
    std::filesystem::remove(out);
    // A .glb header that promises 4096 bytes and ends after 20.
    const std::string glb = outDir() + "/truncated.glb";
    {
        std::ofstream f(glb, std::ios::binary);
        const uint32_t header[5] = {0x46546C67u, 2u, 4096u, 1000u, 0x4E4F534Au};
        f.write(reinterpret_cast<const char*>(header), sizeof header);
    }
    RunResult r = runCanopy("render " + glb + " -o " + out);
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.stderrText.find("truncated.glb"), std::string::npos) << r.stderrText;
    EXPECT_FALSE(std::filesystem::exists(out));

    // A valid glTF with one triangle named "ground": no foliage.
    const std::string gltf = outDir() + "/no-foliage.gltf";
    {
        std::ofstream f(gltf);
        // 3 vec3 positions (36 bytes) + 3 uint16 indices (6 bytes, padded to 8), base64 below.
        const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 0, -1};
        const uint16_t idx[4] = {0, 1, 2, 0};
        std::string bytes(reinterpret_cast<const char*>(pos), 36);
        bytes.append(reinterpret_cast<const char*>(idx), 8);
        static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        std::string b64;
        for (size_t i = 0; i < bytes.size(); i += 3) {
            uint32_t v = uint8_t(bytes[i]) << 16;
            if (i + 1 < bytes.size()) v |= uint8_t(bytes[i + 1]) << 8;
            if (i + 2 < bytes.size()) v |= uint8_t(bytes[i + 2]);
            b64 += table[(v >> 18) & 63];
            b64 += table[(v >> 12) & 63];
            b64 += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
            b64 += i + 2 < bytes.size() ? table[v & 63] : '=';
        }
        f << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
          << R"("meshes":[{"name":"ground","primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
          << R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" << b64 << R"("}],)"
          << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
          << R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,-1],"max":[1,0,0]},)"
          << R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
    }
    // Refused by default (a classification mistake, most likely), naming the file, writing nothing.
    r = runCanopy("render " + gltf + " -o " + out);
    EXPECT_NE(r.exitCode, 0) << r.stderrText;
    EXPECT_NE(r.stderrText.find("no-foliage.gltf"), std::string::npos) << r.stderrText;
    EXPECT_NE(r.stderrText.find("no foliage"), std::string::npos) << r.stderrText;
    EXPECT_FALSE(std::filesystem::exists(out));
    // With --allow-no-foliage: rendered without Canopy (docs/features.md), and said so.
    r = runCanopy("render " + gltf + " --allow-no-foliage -o " + out);
    EXPECT_EQ(r.exitCode, 0) << r.stderrText;
    EXPECT_NE(r.stderrText.find("no-foliage.gltf"), std::string::npos) << r.stderrText;
    EXPECT_NE(r.stderrText.find("no foliage"), std::string::npos) << r.stderrText;
    EXPECT_TRUE(std::filesystem::exists(out));
    std::filesystem::remove(out);
}
#endif
