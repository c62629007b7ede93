// The far tier (issue 24 item 2; docs/lod.md, "The far tier"): trees drawn as their asset's impostor
// against the same trees drawn as leaves by the sample renderer's leaf path (an implementation of its
// own: the leaves' triangles, their baked or constant ambient, Eq. 6 with V from the forest's cascades).
//  * at the switch distance (the crown 12 px across, 8 azimuths) the impostor's picture of a lone tree
//    against the full tree's (every leaf), the renderer's default crown terms on: the mean luminance
//    over the tree's pixels within 3 % (an atlas without the crown's scattered sun left the complete
//    light 4.5 % low: a 5 % bound would not see it lost), and the
//    luminance difference over 4x4-pixel blocks no larger than the LOD leaves' own at that distance
//    (per pixel, at 12 px, either picture is one leaf or sky a pixel: printed, not bounded), in every
//    term (ambient alone, direct alone, complete);
//  * in the blend band, leaves and impostor share the tree's pixels (neither alone, no pixel lost);
//  * every tree behind the camera: nothing drawn, nothing non-finite, no validation error;
//  * the settings the far tier cannot serve are refused by name;
//  * the far tier's density shadow (RenderSettings::impostorLightLeaves): the light map of a tree drawn
//    as its impostor only against the independent ray cast of the full tree's leaves through every
//    texel (count and depths over blocks of texels, as a far cascade's texels see the crown), and V on
//    the ground under far trees against the exact ray cast (ctest/aov_reference.h).
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "aov_reference.h"
#include "impostor_stage.h"
#include "render_frame.h"
#include "renderer_figures.h"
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
    // The renderer's default crown terms (crown_scatter, crown_neighbours ... on): the atlas keeps the
    // scattered sun the leaves had beside V per light bucket. Without it the impostor's direct light
    // was 10.8 % below the full tree's at the switch (docs/lod.md, "The far tier").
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
    // The impostor covers the crown as the leaves do (174 pixels against 160 over the 8 views): its quad
    // spans the whole rectangle the crown covers in the view's cell (seen failing with the rectangle
    // cut to 3/4 of its width and height: 120 pixels).
    EXPECT_GT(d.impostor.impostorPixels, d.impostor.leafPixels * 9 / 10);
    EXPECT_LT(d.impostor.impostorPixels, d.impostor.leafPixels * 13 / 10);
    EXPECT_NEAR(d.impostor.meanImpostor() / d.impostor.meanLeaves(), 1.0, meanTolerance);
    EXPECT_LT(d.impostor.blockRelativeMae(), blockFactor * d.lodLeaves.blockRelativeMae());
}

}  // namespace

TEST(ImpostorLighting, AmbientMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Ambient, 0.03, 1.0);
}

TEST(ImpostorLighting, DirectMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Direct, 0.03, 1.0);
}

TEST(ImpostorLighting, CompleteMatchesTheFullTreeAtTheSwitchDistance) {
    expectLightingMatches(render::Terms::Complete, 0.03, 1.0);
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
    // Looking away: every crown lies behind the eye, so the view's frustum culls every impostor on the
    // CPU (ImpostorStage::build) and nothing is seen. (Before that culling, the quads behind the eye
    // reached the GPU: a quad drawn in screen space with a fixed fragment depth was seen then.)
    const render::RenderedImage away = renderAt(r, eye, eye + (eye - crown.centre));
    EXPECT_EQ(r.renderer->counts().impostors, 0u);
    EXPECT_EQ(geometryPixels(away), 0u);
    EXPECT_EQ(away.nonFiniteValues, 0u);
}

namespace {

// One tree asset (1,000 leaves), `trees` instances on the forest's grid, with its ground.
scene::Scene forestOf(uint32_t trees) {
    scene::ProceduralForestParams params;
    params.treeCount = trees;
    params.assets = 1;
    params.tree.leafCount = 1000;
    return scene::makeProceduralForest(params);
}

// The crown's light map, block by block (blocks of kBlock^2 texels: a far cascade's texels on the
// crown): the map's opacity-weighted count against the ray cast's, and the nearest and farthest depth.
constexpr uint32_t kShadowMap = 64, kBlock = 16;

struct BlockCompare {
    double mapCount = 0.0, exactCount = 0.0, absDifference = 0.0;  // summed over the blocks' mean counts
    double depthError = 0.0;  // the largest |Zn - Zn exact| and |Zf - Zf exact| over the blocks both cover, over the crown's depth extent
    double relativeMae() const { return exactCount > 0.0 ? absDifference / exactCount : 1.0; }
};

// Every texel centre's ray along the light through the full tree (each leaf once), in the dump's
// light clip space (row 0 at clip y = -1, as the readback stores it).
BlockCompare lightMapAgainstRayCast(const render::LightMapDump& lm, const reference::LightCasters& casters) {
    BlockCompare out;
    glm::dmat4 toLight;
    for (int k = 0; k < 16; ++k) toLight[k / 4][k % 4] = double(lm.worldToLight[k]);
    const glm::dmat4 toWorld = glm::inverse(toLight);
    const auto world = [&](double x, double y, double z) {
        const glm::dvec4 w = toWorld * glm::dvec4(x, y, z, 1.0);
        return glm::dvec3(w) / w.w;
    };
    const uint32_t blocks = lm.width / kBlock;
    std::vector<double> map(size_t(blocks) * blocks, 0.0), exact(map.size(), 0.0);
    std::vector<glm::dvec4> depths(map.size(), glm::dvec4(2.0, -2.0, 2.0, -2.0));  // map Zn, Zf, exact Zn, Zf
    double zLo = 2.0, zHi = -2.0;
    std::vector<reference::Hit> hits;
    for (uint32_t y = 0; y < lm.height; ++y)
        for (uint32_t x = 0; x < lm.width; ++x) {
            const double cx = (x + 0.5) / lm.width * 2.0 - 1.0, cy = (y + 0.5) / lm.height * 2.0 - 1.0;
            const glm::dvec3 origin = world(cx, cy, 0.0), far = world(cx, cy, 1.0);
            hits.clear();
            casters.hits(origin, glm::normalize(far - origin), 0.0, &hits);
            std::vector<uint32_t> seen;
            double weight = 0.0;
            const size_t b = size_t(y / kBlock) * blocks + x / kBlock;
            for (const reference::Hit& h : hits) {
                if (h.leafId == 0 || std::find(seen.begin(), seen.end(), h.leafId) != seen.end()) continue;
                seen.push_back(h.leafId);
                weight += 1.0;  // the procedural tree's leaves share one transparency: the map counts leaves x countScale
                const double z = h.t / glm::length(far - origin);
                depths[b].z = std::min(depths[b].z, z), depths[b].w = std::max(depths[b].w, z);
                zLo = std::min(zLo, z), zHi = std::max(zHi, z);
            }
            exact[b] += weight;
            const float* t = &lm.rgba[4 * (size_t(y) * lm.width + x)];
            if (t[2] > 0.f) {
                map[b] += double(t[2]);
                depths[b].x = std::min(depths[b].x, double(t[0])), depths[b].y = std::max(depths[b].y, double(t[1]));
            }
        }
    for (size_t b = 0; b < map.size(); ++b) {
        out.mapCount += map[b], out.exactCount += exact[b], out.absDifference += std::abs(map[b] - exact[b]);
        if (map[b] > 0.0 && exact[b] > 0.0)
            out.depthError = std::max({out.depthError, std::abs(depths[b].x - depths[b].z) / (zHi - zLo),
                                       std::abs(depths[b].y - depths[b].w) / (zHi - zLo)});
    }
    return out;
}

// The lone tree's light map (one map fitted to it) with every tree an impostor (impostorLightLeaves
// `leaves`), or with its leaves (impostors off: the LOD level the camera gives, here full detail).
render::LightMapDump farTreeLightMap(const scene::Scene& scene, bool impostors, uint32_t leaves) {
    const Crown crown = firstCrown(scene);
    render::RenderSettings s = view(crown, 200.f, render::Terms::Direct, impostors, 1e6f);
    s.cascades = 1;
    s.lightMapSize = kShadowMap;
    s.captureLightMap = true;
    s.impostorLightLeaves = leaves;
    Renderer r = makeRenderer(scene, s);
    render::RenderedImage img;
    if (!r.renderer) return img.lightMap;
    r.frame.captureLightMap = true;
    std::string error;
    EXPECT_TRUE(r.renderer->renderFrame(r.frame, &img, nullptr, &error)) << error;
    return img.lightMap;
}

}  // namespace

// The far tree's density shadow: at the far tier's leaves (RenderSettings::impostorLightLeaves), the
// crown's count per block of 16^2 texels (the crown 4 texels across, as in a far cascade) against the
// ray cast of every leaf: the sum within 20 %, the blocks' relative MAE below 0.3 and their depths
// within 0.6 of the crown's depth extent (measured at 16 leaves: +16.8 %, 0.249, 0.523; at 4 leaves
// +12.7 %, 0.155, 0.238: a few grown leaves are a coarse sampling of the crown, whose depths at a
// block's edge are a grown leaf's); the full tree's own map is the control (the same comparison, the
// harness's own error: +0.0 %, 0.002, 0.000). The default leaf (physical) weighs every leaf 1 in the map.
TEST(ImpostorShadow, TheFarTreesLightMapCarriesTheCrownsCount) {
    const scene::Scene scene = row(1);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    const BlockCompare full = lightMapAgainstRayCast(farTreeLightMap(scene, false, 0), *casters);
    const BlockCompare far = lightMapAgainstRayCast(farTreeLightMap(scene, true, render::RenderSettings{}.impostorLightLeaves), *casters);
    for (const auto& [name, c] : {std::pair{"full tree", full}, std::pair{"far tier", far}})
        std::printf("light map of the %s against the ray cast over %ux%u-texel blocks: count %.1f vs %.1f (%+.1f %%), block MAE %.3f, "
                    "depth error %.3f of the crown's depth\n",
                    name, kBlock, kBlock, c.mapCount, c.exactCount, 100.0 * (c.mapCount / c.exactCount - 1.0), c.relativeMae(),
                    c.depthError);
    ASSERT_GT(full.exactCount, 100.0);
    EXPECT_NEAR(full.mapCount / full.exactCount, 1.0, 0.02);
    EXPECT_LT(full.relativeMae(), 0.05);
    EXPECT_NEAR(far.mapCount / far.exactCount, 1.0, 0.20);
    EXPECT_LT(far.relativeMae(), 0.3);
    EXPECT_LT(far.depthError, 0.6);
}

// V on the ground under far trees (every tree an impostor) against the exact ray cast of the full
// trees: the light the ground loses, 1 - mean V over the ground's pixels, within 35 % of the exact's
// (the leaves' own path, printed beside it, is the model's error at this map size). Without the far
// tier's density shadow the ground loses nothing.
TEST(ImpostorShadow, TheGroundUnderFarTreesIsShadowed) {
    const scene::Scene scene = forestOf(9);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    // 0: the trees' LOD leaves (the yardstick, printed); then the default far tier (4 leaves measured
    // +72.6 %, docs/lod.md: not run here, to keep the test's time).
    for (const uint32_t farLeaves : {0u, render::RenderSettings{}.impostorLightLeaves}) {
        const bool impostors = farLeaves > 0;
        render::RenderSettings s = bench::vAgainstRayCastSettings(160, 120, 512);
        s.impostorLightLeaves = farLeaves;
        s.cameraPosition = glm::vec3(0.f, 45.f, -40.f);
        s.cameraTarget = glm::vec3(0.f, 0.f, 0.f);
        s.cascades = 1;
        s.aovs = true;
        s.lod = true;
        s.impostors = impostors;
        s.impostorPixels = 1e6f;
        render::RenderedImage img;
        render::RenderStats stats;
        std::string error;
        ASSERT_TRUE(render::renderScene(*test::testHost(), scene, s, &img, &stats, &error)) << error;
        const test::AovError e =
            test::aovError(bench::aovPlanesOf(img.aov, 0), *casters, bench::aovLightOf(render::createdLights(s).front()), 1e-3);
        const double lost = 1.0 - e.receiver.meanRendered, exactLost = 1.0 - e.receiver.meanExact;
        std::printf("%s %u: ground %zu pixels, light lost %.4f (exact %.4f, %+.1f %%); shadowed ground mean V %.4f (exact %.4f)\n",
                    impostors ? "far tier, leaves" : "leaves", farLeaves, e.receiver.pixels, lost, exactLost, 100.0 * (lost / exactLost - 1.0),
                    e.receiverShadowed.meanRendered, e.receiverShadowed.meanExact);
        ASSERT_GT(e.receiver.pixels, 2000u);
        ASSERT_GT(exactLost, 0.02);
        if (farLeaves == render::RenderSettings{}.impostorLightLeaves) {
            EXPECT_NEAR(lost / exactLost, 1.0, 0.35);
        }
    }
}

namespace {

// One of the far tier's light economies off and on (`toggle`: RenderSettings::impostorLightCull, or
// farCasterTiles), on the 400-tree forest seen in part from above under 3 cascades, V against the
// exact ray cast of every tree's leaves: the error and mean V of the ground and the foliage, errors[0]
// with it off, errors[1] on; `counts` the renderer's counts after each second frame.
void lightEconomies(float switchPixels, void (*toggle)(render::RenderSettings*, bool), test::AovError errors[2],
                    render::SceneCounts counts[2]) {
    const scene::Scene scene = forestOf(400);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    for (const bool on : {false, true}) {
        render::RenderSettings s = bench::vAgainstRayCastSettings(160, 120, 256);
        s.cameraPosition = glm::vec3(10.f, 50.f, -8.f);
        s.cameraTarget = glm::vec3(10.f, 0.f, 4.f);
        s.cascades = 3;
        s.aovs = true;
        s.lod = s.impostors = true;
        s.impostorPixels = switchPixels;
        s.impostorCell = 8;
        toggle(&s, on);
        Renderer r = makeRenderer(scene, s);
        ASSERT_TRUE(r.renderer);
        renderAt(r, *s.cameraPosition, *s.cameraTarget);  // the first frame: no cascades known yet, nothing culled
        EXPECT_EQ(r.renderer->counts().farLightCulled, 0u);
        const render::RenderedImage img = renderAt(r, *s.cameraPosition, *s.cameraTarget);
        counts[on] = r.renderer->counts();
        errors[on] = test::aovError(bench::aovPlanesOf(img.aov, 0), *casters, bench::aovLightOf(render::createdLights(s).front()), 1e-3);
        const size_t lastLayer = counts[on].lightLayerInstances.empty() ? 0 : counts[on].lightLayerInstances.back();
        std::printf("switch %g px, economy %s: of 400 trees %zu left out of the light pass, %zu cast by tiles; last layer %zu "
                    "instances; ground %zu pixels, V MAE %.4f, mean V %.4f (exact %.4f); foliage %zu pixels, V MAE %.4f, mean V "
                    "%.4f (exact %.4f)\n",
                    double(switchPixels), on ? "on" : "off", counts[on].farLightCulled, counts[on].farLightTiled, lastLayer,
                    errors[on].receiver.pixels, errors[on].receiver.meanAbsolute, errors[on].receiver.meanRendered,
                    errors[on].receiver.meanExact, errors[on].foliage.pixels, errors[on].foliage.meanAbsolute,
                    errors[on].foliage.meanRendered, errors[on].foliage.meanExact);
    }
}

void cullFarCasters(render::RenderSettings* s, bool on) { s->impostorLightCull = on; }

void expectSameLight(const test::AovError errors[2]) {
    ASSERT_GT(errors[0].receiver.pixels, 2000u);
    ASSERT_GT(errors[0].foliage.pixels, 2000u);
    ASSERT_LT(errors[0].receiver.meanExact, 0.9);  // the view's ground is under the forest's shadow
    for (const auto& [with, without] : {std::pair{errors[1].receiver, errors[0].receiver}, std::pair{errors[1].foliage, errors[0].foliage}}) {
        EXPECT_EQ(with.pixels, without.pixels);
        EXPECT_NEAR(with.meanAbsolute, without.meanAbsolute, 1e-3);
        EXPECT_NEAR(with.meanRendered, without.meanRendered, 1e-3);
    }
}

}  // namespace

// The far caster culling (RenderSettings::impostorLightCull, lod_stage.h FarCasterView): a forest of
// 400 trees, every one an impostor, seen in part from above under cascades; from the second frame on
// the trees whose light columns miss the view are left out of the light pass. V at every pixel against
// the exact ray cast of every tree's leaves: the culling drops trees and changes neither the ground's
// nor the foliage's error nor their mean V by more than 1e-3 (the culled trees shade no pixel in view;
// the cascades' depth ranges, fitted to what they draw, move the depths' low bits). Culling by the
// crown's sphere alone, without its light column, loses the shadows that trees beside the view cast
// into it (seen: the ground's mean V then differs).
TEST(ImpostorShadow, FarCastersOutOfViewShadeNothingInView) {
    test::AovError errors[2];
    render::SceneCounts counts[2];
    lightEconomies(1e6f, [](render::RenderSettings* s, bool on) { s->farCasterTiles = 0, cullFarCasters(s, on); }, errors,
                   counts);  // every tree an impostor alone
    EXPECT_EQ(counts[0].farLightCulled, 0u);
    EXPECT_GT(counts[1].farLightCulled, 100u);
    expectSameLight(errors);
}

// The far casters merged per ground tile (RenderSettings::farCasterTiles, far_caster_tiles.h): the
// 400-tree forest, every tree an impostor alone, with the far caster culling, tiles of about 16
// trees against none: the light pass's last layer draws a tile as one instance, and V against the
// exact ray cast moves by at most 1e-3 on the ground and the foliage (the same leaves, the same
// places; the tile's transform is applied on the CPU, the trees' on the GPU).
TEST(ImpostorShadow, TiledFarCastersShadeAsTheirTrees) {
    test::AovError errors[2];
    render::SceneCounts counts[2];
    lightEconomies(1e6f, [](render::RenderSettings* s, bool on) { s->farCasterTiles = on ? 16u : 0u; }, errors, counts);
    EXPECT_EQ(counts[0].farLightTiled, 0u);
    EXPECT_GT(counts[1].farLightTiled, 100u);
    ASSERT_FALSE(counts[0].lightLayerInstances.empty());
    ASSERT_EQ(counts[0].lightLayerInstances.size(), counts[1].lightLayerInstances.size());
    EXPECT_LT(counts[1].lightLayerInstances.back() * 4, counts[0].lightLayerInstances.back());
    expectSameLight(errors);
}

// The near trees' coarsest level in the layers shading does not read for them (LodStage::build's
// `layers`, on with the far tier's light economies): at the default 12 px switch every tree of the
// view is leaves, most of them inside the first layer's window; the light as without it (bound 1e-3;
// seen failing with the coarsest level given in the finer layers instead of the coarser ones).
TEST(ImpostorShadow, CoarseOuterLayersShadeAsTheFullOnes) {
    test::AovError errors[2];
    render::SceneCounts counts[2];
    lightEconomies(12.f, cullFarCasters, errors, counts);
    expectSameLight(errors);
}

// The main pass draws what is in view (MainPass::prepareLod): nine trees (their foliage and trunk
// draws), every one in view, then every one behind the camera: 18 instance records, then none and
// no tree pixel. With the far tier and every crown below ImpostorStage::kTrunklessPixels, the trees
// are impostors with neither leaves nor trunk drawn: 0 records, 9 impostors.
TEST(ImpostorScene, TheMainPassDrawsTheTreesInView) {
    const scene::Scene scene = row(9);
    const Crown crown = firstCrown(scene);
    const glm::vec3 middle = crown.centre + glm::vec3(24.f, 0.f, 0.f);  // the row's middle tree (6 m apart)
    for (const bool impostors : {false, true}) {
        render::RenderSettings s = view(crown, 4.f, render::Terms::Complete, impostors, 1e6f);
        s.fovYDegrees = 60.f;
        Renderer r = makeRenderer(scene, s);
        ASSERT_TRUE(r.renderer);
        const glm::vec3 eye = middle + glm::vec3(0.f, 20.f, -150.f);
        EXPECT_GT(geometryPixels(renderAt(r, eye, middle)), 10u);
        EXPECT_EQ(r.renderer->counts().mainPassInstances, impostors ? 0u : 18u);
        EXPECT_EQ(r.renderer->counts().impostors, impostors ? 9u : 0u);
        EXPECT_EQ(geometryPixels(renderAt(r, eye, eye + (eye - middle))), 0u);
        EXPECT_EQ(r.renderer->counts().mainPassInstances, 0u);
    }
}

// The far tier's impostors alone are drawn at one depth per quad, front to back (impostor_stage.h):
// the nearest crown must still be what a pixel shows. Nine trees in a row seen nearly end-on, every
// crown about 24 px across, every tree an impostor alone (the switch at 1e6 px), their quads overlapping: per foliage pixel
// the distance of its point P from the eye against the exact first leaf hit along the ray from the
// eye toward P (the ray cast of every tree's leaves). A pixel showing a crown behind a nearer one's
// leaves is at least the row's spacing less the crowns' depth too far; at most 10 % of the pixels
// may be more than a crown radius beyond the first hit (measured 6.2 % of 451 pixels: a texel's point
// is the crown's surface as its view saw it; seen failing with the quads drawn back to front at one
// constant depth, the last drawn crown shown: 26.6 %).
TEST(ImpostorScene, TheNearestCrownIsSeen) {
    const scene::Scene scene = row(9);
    const Crown crown = firstCrown(scene);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    const float pixels = 24.f;
    render::RenderSettings s = view(crown, pixels, render::Terms::Complete, true, 1e6f);
    s.aovs = true;
    const float distance = crown.radius * float(kHeight) / (pixels * std::tan(glm::radians(kFov) * 0.5f));
    const glm::vec3 eye = crown.centre + distance * glm::normalize(glm::vec3(-1.f, 0.08f, 0.03f));
    Renderer r = makeRenderer(scene, s);
    ASSERT_TRUE(r.renderer);
    const render::RenderedImage img = renderAt(r, eye, crown.centre + glm::vec3(24.f, 0.f, 0.f));
    EXPECT_EQ(r.renderer->counts().impostors, 9u);
    const test::AovPlanes planes = bench::aovPlanesOf(img.aov, 0);
    size_t foliage = 0, behind = 0;
    std::vector<reference::Hit> hits;
    for (const glm::vec4& pc : planes.positionClass) {
        if (pc.w != 1.f) continue;
        const glm::dvec3 origin(eye), point = glm::dvec3(glm::vec3(pc));
        hits.clear();
        casters->hits(origin, glm::normalize(point - origin), 0.0, &hits);
        double first = glm::distance(origin, point);
        for (const reference::Hit& h : hits)
            if (h.leafId != 0) first = std::min(first, h.t);
        ++foliage;
        behind += glm::distance(origin, point) - first > double(crown.radius);
    }
    std::printf("nine crowns in a row, end-on, 24 px: %zu foliage pixels, %zu (%.1f %%) more than a crown radius (%.2f m) behind the first leaf hit\n",
                foliage, behind, 100.0 * double(behind) / double(std::max<size_t>(foliage, 1)), double(crown.radius));
    ASSERT_GT(foliage, 30u);
    EXPECT_LE(behind * 10, foliage);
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
    s.impostorLightBuckets = 0;
    EXPECT_FALSE(render::SceneRenderer::create(*test::testHost(), scene, s, &error));
    EXPECT_NE(error.find("light buckets"), std::string::npos) << error;
    s.impostorLightBuckets = 8;
    s.lighting = render::Lighting::Baseline;
    EXPECT_FALSE(render::SceneRenderer::create(*test::testHost(), scene, s, &error));
    EXPECT_NE(error.find("lighting canopy"), std::string::npos) << error;
}

