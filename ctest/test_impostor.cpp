// The far tier (issue 24 item 2; docs/lod.md, "The far tier"): trees drawn as their asset's impostor
// against the same trees drawn as leaves by the sample renderer's leaf path (an implementation of its
// own: the leaves' triangles, their baked or constant ambient, Eq. 6 with V from the forest's cascades).
//  * at the switch distance (the crown 12 px across, 8 azimuths) the impostor's picture of a lone tree
//    against the full tree's (every leaf): the mean luminance over the tree's pixels within 5 %, and the
//    luminance difference over 4x4-pixel blocks no larger than the LOD leaves' own at that distance
//    (per pixel, at 12 px, either picture is one leaf or sky a pixel: printed, not bounded), in every
//    term (ambient alone, direct alone, complete);
//  * in the blend band, leaves and impostor share the tree's pixels (neither alone, no pixel lost);
//  * every tree behind the camera: nothing drawn, nothing non-finite, no validation error;
//  * the settings the far tier cannot serve are refused by name.
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "impostor_stage.h"
#include "render_frame.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;

namespace {

// One tree asset, `trees` instances in a row along +X (6 m apart), no ground: every lit pixel is a tree's.
scene::Scene row(uint32_t trees) {
    scene::ProceduralForestParams params;
    params.treeCount = trees;
    params.assets = 1;
    params.ground = false;
    params.tree.leafCount = 1000;
    return scene::makeProceduralForest(params);
}

// The tree's crown (the first instance's) and the distance at which it projects `pixels` across.
struct Crown {
    glm::vec3 centre{0.f};
    float radius = 0.f;
};

Crown firstCrown(const scene::Scene& scene) {
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const scene::Primitive& p : scene.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage) continue;
        for (const glm::vec3& v : p.positions) lo = glm::min(lo, v), hi = glm::max(hi, v);
    }
    const glm::mat4& m = scene.instanceSets.front().transforms.front();
    const float scale = std::max({glm::length(glm::vec3(m[0])), glm::length(glm::vec3(m[1])), glm::length(glm::vec3(m[2]))});
    return {glm::vec3(m * glm::vec4(0.5f * (lo + hi), 1.f)), 0.5f * glm::length(hi - lo) * scale};
}

constexpr uint32_t kWidth = 96, kHeight = 96;
constexpr float kFov = 8.f;  // a narrow view: the crown 12 px across at a few tens of metres

render::RenderSettings view(const Crown& crown, float pixels, render::Terms terms, bool impostors, float switchPixels) {
    render::RenderSettings s = test::smallRender(kWidth, kHeight, 512);
    s.fovYDegrees = kFov;
    const float distance = crown.radius * float(kHeight) / (pixels * std::tan(glm::radians(kFov) * 0.5f));
    // From the side and a little above, as a far tree is seen.
    const glm::vec3 dir = glm::normalize(glm::vec3(0.3f, 0.12f, 1.f));
    s.cameraPosition = crown.centre + dir * distance;
    s.cameraTarget = crown.centre;
    s.terms = terms;
    s.lod = true;
    s.impostors = impostors;
    s.impostorPixels = switchPixels;
    s.cascades = 3;
    return s;
}

double luminance(const float* rgba) { return 0.2126 * rgba[0] + 0.7152 * rgba[1] + 0.0722 * rgba[2]; }

struct Difference {
    size_t treePixels = 0, leafPixels = 0, impostorPixels = 0;
    double absSum = 0.0, leafSum = 0.0, impostorSum = 0.0;  // luminance over the tree pixels
    // The same over 4x4-pixel blocks (a block's luminance: the sum over its pixels, sky 0): the
    // pictures at the scale of the crown, where one pixel's leaf or sky no longer counts.
    double blockAbsSum = 0.0, blockLeafSum = 0.0;
    double blockRelativeMae() const { return blockLeafSum > 0.0 ? blockAbsSum / blockLeafSum : 1.0; }
    // sum |L_imp - L_leaves| / sum L_leaves over the union of the two pictures' tree pixels.
    double relativeMae() const { return leafSum > 0.0 ? absSum / leafSum : 1.0; }
    double meanLeaves() const { return leafSum / double(std::max<size_t>(leafPixels, 1)); }
    double meanImpostor() const { return impostorSum / double(std::max<size_t>(impostorPixels, 1)); }
};

void accumulate(const render::RenderedImage& leaves, const render::RenderedImage& impostor, Difference* d) {
    if (leaves.rgba.size() != impostor.rgba.size() || leaves.rgba.empty()) {
        ADD_FAILURE() << "the two pictures differ in size or are empty";
        return;
    }
    for (size_t p = 0; p < size_t(leaves.width) * leaves.height; ++p) {
        const bool l = leaves.rgba[4 * p + 3] > 0.5f, i = impostor.rgba[4 * p + 3] > 0.5f;
        if (!l && !i) continue;
        ++d->treePixels;
        const double ll = l ? luminance(&leaves.rgba[4 * p]) : 0.0, li = i ? luminance(&impostor.rgba[4 * p]) : 0.0;
        if (l) ++d->leafPixels, d->leafSum += ll;

        if (i) ++d->impostorPixels, d->impostorSum += li;
        d->absSum += std::abs(ll - li);
    }
    const uint32_t block = 4;
    for (uint32_t by = 0; by + block <= leaves.height; by += block)
        for (uint32_t bx = 0; bx + block <= leaves.width; bx += block) {
            double ll = 0.0, li = 0.0;
            for (uint32_t y = by; y < by + block; ++y)
                for (uint32_t x = bx; x < bx + block; ++x) {
                    const size_t p = size_t(y) * leaves.width + x;
                    if (leaves.rgba[4 * p + 3] > 0.5f) ll += luminance(&leaves.rgba[4 * p]);
                    if (impostor.rgba[4 * p + 3] > 0.5f) li += luminance(&impostor.rgba[4 * p]);
                }
            d->blockAbsSum += std::abs(ll - li);
            d->blockLeafSum += ll;
        }
}

// The impostor's only surface is the sky elsewhere: alpha 0 where nothing was drawn.
size_t geometryPixels(const render::RenderedImage& img) {
    size_t n = 0;
    for (size_t p = 0; p < size_t(img.width) * img.height; ++p) n += img.rgba[4 * p + 3] > 0.5f;
    return n;
}

struct Renderer {
    std::unique_ptr<render::SceneRenderer> renderer;
    render::FrameParams frame;
};

Renderer makeRenderer(const scene::Scene& scene, const render::RenderSettings& s) {
    Renderer r;
    std::string error;
    r.renderer = render::SceneRenderer::create(*test::testHost(), scene, s, &error);
    EXPECT_TRUE(r.renderer) << error;
    if (r.renderer) {
        EXPECT_TRUE(r.renderer->frameFromSettings(&r.frame, &error)) << error;
    }
    return r;
}

render::RenderedImage renderAt(Renderer& r, const glm::vec3& eye, const glm::vec3& target) {
    render::RenderedImage img;
    if (!r.renderer) return img;
    r.frame.camera.position = eye;
    r.frame.camera.target = target;
    std::string error;
    EXPECT_TRUE(r.renderer->renderFrame(r.frame, &img, nullptr, &error)) << error;
    EXPECT_EQ(img.nonFiniteValues, 0u);
    return img;
}

// The lone tree at the distance where its crown is `pixels` across, seen from 8 azimuths (6.6 degrees
// above the crown's centre, as a far tree is seen): the full tree (every leaf, LOD off) against its
// impostor, and, as the yardstick of what another sampling of the same crown gives, against the LOD
// leaves at that distance (the tree as drawn just before the switch).
struct Differences {
    Difference impostor, lodLeaves;
};

Differences fullTreeAgainstImpostor(const scene::Scene& scene, render::Terms terms, float pixels) {
    const Crown crown = firstCrown(scene);
    render::RenderSettings full = view(crown, pixels, terms, false, pixels);
    full.lod = false;
    Renderer leaves = makeRenderer(scene, full);
    Renderer lod = makeRenderer(scene, view(crown, pixels, terms, false, pixels));
    Renderer impostor = makeRenderer(scene, view(crown, pixels, terms, true, 1e6f));
    const float distance = crown.radius * float(kHeight) / (pixels * std::tan(glm::radians(kFov) * 0.5f));
    Differences d;
    for (int k = 0; k < 8; ++k) {
        const float azimuth = glm::radians(45.f * float(k) + 10.f);
        const glm::vec3 eye = crown.centre + distance * glm::normalize(glm::vec3(std::cos(azimuth), 0.115f, std::sin(azimuth)));
        const render::RenderedImage reference = renderAt(leaves, eye, crown.centre);
        accumulate(reference, renderAt(impostor, eye, crown.centre), &d.impostor);
        accumulate(reference, renderAt(lod, eye, crown.centre), &d.lodLeaves);
    }
    return d;
}

void print(const char* what, render::Terms terms, const Difference& d) {
    std::printf("%s, terms %s: tree pixels %zu (full tree %zu, other %zu), relative luminance MAE per pixel %.4f, per 4x4 block %.4f, "
                "mean %.4f vs %.4f (%+.2f %%)\n",
                what, render::termsName(terms), d.treePixels, d.leafPixels, d.impostorPixels, d.relativeMae(), d.blockRelativeMae(),
                d.meanImpostor(), d.meanLeaves(), 100.0 * (d.meanImpostor() / d.meanLeaves() - 1.0));
}

// Tolerances: the impostor's mean luminance over the tree within `meanTolerance` of the full tree's,
// and its per-block MAE at most `blockFactor` times the LOD leaves' own.
void expectLightingMatches(render::Terms terms, double meanTolerance, double blockFactor) {
    const scene::Scene scene = row(1);
    const float switchPixels = 12.f;
    const Differences d = fullTreeAgainstImpostor(scene, terms, switchPixels);
    print("impostor against the full tree at 12 px", terms, d.impostor);
    print("LOD leaves against the full tree at 12 px", terms, d.lodLeaves);
    ASSERT_GT(d.impostor.leafPixels, 100u);
    EXPECT_GT(d.impostor.impostorPixels, d.impostor.leafPixels * 7 / 10);
    EXPECT_LT(d.impostor.impostorPixels, d.impostor.leafPixels * 13 / 10);
    EXPECT_NEAR(d.impostor.meanImpostor() / d.impostor.meanLeaves(), 1.0, meanTolerance);
    EXPECT_LT(d.impostor.blockRelativeMae(), blockFactor * d.lodLeaves.blockRelativeMae());
}

}  // namespace

TEST(ImpostorLighting, AmbientMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Ambient, 0.05, 1.0);
}

TEST(ImpostorLighting, DirectMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Direct, 0.05, 1.0);
}

TEST(ImpostorLighting, CompleteMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Complete, 0.05, 1.0);
}

TEST(ImpostorBlend, TheBandSharesTheTreesPixels) {
    const scene::Scene scene = row(1);
    const Crown crown = firstCrown(scene);
    const float tanHalf = std::tan(glm::radians(kFov) * 0.5f);
    // The crown 15 px across with the switch at 12 px: fade 0.5 (impostorFade), leaves and impostor both drawn.
    EXPECT_NEAR(render::impostorFade(crown.radius, crown.radius * float(kHeight) / (15.f * tanHalf), tanHalf, float(kHeight), 12.f), 0.5f,
                1e-3f);
    Renderer leaves = makeRenderer(scene, view(crown, 15.f, render::Terms::Complete, false, 12.f));
    Renderer blended = makeRenderer(scene, view(crown, 15.f, render::Terms::Complete, true, 12.f));
    Renderer impostor = makeRenderer(scene, view(crown, 15.f, render::Terms::Complete, true, 1e6f));
    ASSERT_TRUE(leaves.renderer && blended.renderer && impostor.renderer);
    const glm::vec3 eye = blended.frame.camera.position, target = blended.frame.camera.target;
    const render::RenderedImage l = renderAt(leaves, eye, target), b = renderAt(blended, eye, target), i = renderAt(impostor, eye, target);
    EXPECT_EQ(blended.renderer->counts().impostors, 1u);
    // Every blended tree pixel is the leaves' or the impostor's own pixel, and both give some.
    size_t fromLeaves = 0, fromImpostor = 0, neither = 0;
    for (size_t p = 0; p < size_t(b.width) * b.height; ++p) {
        if (!(b.rgba[4 * p + 3] > 0.5f)) continue;
        const auto same = [&](const render::RenderedImage& o) {
            return o.rgba[4 * p + 3] > 0.5f && std::abs(o.rgba[4 * p] - b.rgba[4 * p]) < 1e-5f && std::abs(o.rgba[4 * p + 1] - b.rgba[4 * p + 1]) < 1e-5f;
        };
        if (same(l)) ++fromLeaves;
        else if (same(i)) ++fromImpostor;
        else ++neither;
    }
    std::printf("band (fade 0.5): blended tree pixels from the leaves %zu, from the impostor %zu, neither %zu\n", fromLeaves, fromImpostor, neither);
    // Fade 0.5: each gives about half (a leaf shader that ignored the fade gave 27 and 7).
    EXPECT_GT(fromLeaves * 10, (fromLeaves + fromImpostor) * 3);
    EXPECT_GT(fromImpostor * 10, (fromLeaves + fromImpostor) * 3);
    EXPECT_LE(neither, (fromLeaves + fromImpostor) / 20);
    // The same frame again: the dither is a function of the pixel alone, the picture identical.
    const render::RenderedImage again = renderAt(blended, eye, target);
    EXPECT_EQ(again.rgba, b.rgba);
}

TEST(ImpostorScene, EveryTreeBehindTheCamera) {
    const scene::Scene scene = row(9);
    const Crown crown = firstCrown(scene);
    render::RenderSettings s = view(crown, 4.f, render::Terms::Complete, true, 1e6f);
    s.aovs = true;
    Renderer r = makeRenderer(scene, s);
    ASSERT_TRUE(r.renderer);
    const glm::vec3 eye = *s.cameraPosition;
    // The control: looking at the trees, they are there.
    EXPECT_GT(geometryPixels(renderAt(r, eye, crown.centre)), 10u);
    // Looking away: every impostor quad is given to the GPU, each lies behind the eye, none is seen.
    const render::RenderedImage away = renderAt(r, eye, eye + (eye - crown.centre));
    EXPECT_EQ(r.renderer->counts().impostors, 9u);
    EXPECT_EQ(geometryPixels(away), 0u);
    EXPECT_EQ(away.nonFiniteValues, 0u);
}

TEST(ImpostorSettings, RefusedByName) {
    const scene::Scene scene = row(1);
    std::string error;
    render::RenderSettings s = test::smallRender(32, 32, 64);
    s.impostors = true;
    EXPECT_FALSE(render::SceneRenderer::create(*test::testHost(), scene, s, &error));
    EXPECT_NE(error.find("level of detail"), std::string::npos) << error;
    s.lod = true;
    s.impostorPixels = std::nanf("");
    EXPECT_FALSE(render::SceneRenderer::create(*test::testHost(), scene, s, &error));
    EXPECT_NE(error.find("switch size"), std::string::npos) << error;
    s.impostorPixels = 12.f;
    s.lighting = render::Lighting::Baseline;
    EXPECT_FALSE(render::SceneRenderer::create(*test::testHost(), scene, s, &error));
    EXPECT_NE(error.find("lighting canopy"), std::string::npos) << error;
}

