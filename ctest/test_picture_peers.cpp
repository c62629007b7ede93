// canopy_picture --peers (ctest/bench/picture_peers.h, docs/picture.md "The peers' shading"): a peer's
// V put into the baseline's shading, on one leaf quad over a ground, sun slanted, against analytic
// answers:
//  * V = 1 gives the lit Lambert ground C (colour cos θ + ambient), V = 0 the shadowed C ambient;
//  * the baseline's own V (its AOV) gives the baseline's rendered picture back;
//  * the V looked up at the AOV's positions: the ray cast's is the leaf's transparency in the leaf's
//    shadow, 1 beside it and 1 on the leaf (its own surface not counted); the depth map's 0 in the
//    shadow (binary leaves), the 16 opacity slices' the transparency (behind the crown they hold the sum);
//    with the physical leaf (no straight light through the lamina) the ray cast's and the slices' 0.
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <cmath>
#include <string>

#include "picture_peers.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

constexpr float kLeafTransparency = 0.3f;
const glm::vec3 kGroundColour(0.5f, 0.4f, 0.3f);
const glm::dvec3 kLight = glm::normalize(glm::dvec3(0.35, -1.0, 0.2));  // where the light travels

scene::Scene leafOverGround() {
    scene::Scene s;
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = {0.1f, 0.6f, 0.1f, 1.f};
    leaf.transparency = kLeafTransparency;
    leaf.doubleSided = true;
    scene::Material ground;
    ground.name = "ground";
    ground.baseColor = glm::vec4(kGroundColour, 1.f);
    s.materials = {leaf, ground};
    scene::Primitive quad = test::quadPrimitive("leaf", scene::SurfaceClass::Foliage, 0, {-0.6f, 2, 0.6f}, {1.2f, 0, 0}, {0, 0, -1.2f});
    quad.leafIds.assign(4, 1);
    s.primitives.push_back(quad);
    s.leaves.push_back({0, 0, 2, kLeafTransparency});
    s.primitives.push_back(test::quadPrimitive("ground", scene::SurfaceClass::Receiver, 1, {-4, 0, 4}, {8, 0, 0}, {0, 0, -8}));
    return s;
}

render::RenderSettings baselineSettings(render::Terms terms) {
    render::RenderSettings s;
    s.lighting = render::Lighting::Baseline;
    s.terms = terms;
    s.width = 80;
    s.height = 60;
    s.shadowMapSize = 512;
    s.lightDirection = glm::vec3(kLight);
    s.cameraPosition = glm::vec3(3.f, 5.f, 2.f);
    s.cameraTarget = glm::vec3(0.f, 0.5f, 0.f);
    s.aovs = true;
    return s;
}

render::RenderedImage renderBaseline(const scene::Scene& scene, render::Terms terms) {
    render::RenderedImage image;
    render::RenderStats stats;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, baselineSettings(terms), &image, &stats, &error)) << error;
    return image;
}

// Where a ground point's ray to the light crosses the leaf's plane y = 2: inside the quad by `margin`
// (1), outside it by `margin` (0), or too near its edge to say (-1).
int inLeafShadow(const glm::dvec3& p, double margin) {
    const glm::dvec3 q = p - kLight * ((2.0 - p.y) / -kLight.y);
    const double edge = std::max(std::abs(q.x), std::abs(q.z));
    return edge < 0.6 - margin ? 1 : edge > 0.6 + margin ? 0 : -1;
}

}  // namespace

TEST(PicturePeers, ComposedPicturesAreTheLambertValuesAndTheBaselinesOwn) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = leafOverGround();
    const render::RenderedImage complete = renderBaseline(scene, render::Terms::Complete);
    const render::RenderedImage ambient = renderBaseline(scene, render::Terms::Ambient);
    const render::RenderedImage albedo = renderBaseline(scene, render::Terms::None);
    ASSERT_EQ(complete.aov.lightCount, 1u);
    const render::RenderSettings settings = baselineSettings(render::Terms::Complete);
    const picture::BaselineParts parts = picture::baselineParts(ambient, albedo, complete.aov, kLight, glm::dvec3(settings.lightColor));
    const size_t pixels = size_t(complete.width) * complete.height;
    const std::vector<float> lit(pixels, 1.f), shadowed(pixels, 0.f);
    const std::vector<glm::dvec3> allLit = picture::composeWithV(parts, lit, true), allShadowed = picture::composeWithV(parts, shadowed, true);
    const glm::dvec3 c(kGroundColour), sun(settings.lightColor), sky(settings.ambientColor);
    const glm::dvec3 litLambert = c * (sun * -kLight.y + sky), shadowedLambert = c * sky;  // the ground's normal is +Y
    size_t ground = 0;
    for (size_t i = 0; i < pixels; ++i) {
        if (complete.aov.position[i * 4 + 3] != 3.f) continue;
        ++ground;
        for (int k = 0; k < 3; ++k) {
            ASSERT_NEAR(allLit[i][k], litLambert[k], 2e-3 * litLambert[k]) << "pixel " << i << " channel " << k;
            ASSERT_NEAR(allShadowed[i][k], shadowedLambert[k], 2e-3 * shadowedLambert[k]) << "pixel " << i << " channel " << k;
        }
    }
    EXPECT_GT(ground, pixels / 4);
    // The baseline's own V composed is its rendered picture (leaf pixels too: two-sided Lambert).
    std::vector<float> ownV(pixels);
    for (size_t i = 0; i < pixels; ++i) ownV[i] = complete.aov.visibility[i * 4];
    const std::vector<glm::dvec3> own = picture::composeWithV(parts, ownV, true);
    size_t covered = 0;
    for (size_t i = 0; i < pixels; ++i) {
        if (!(complete.aov.position[i * 4 + 3] > 0.5f)) continue;
        ++covered;
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(own[i][k], complete.rgba[i * 4 + size_t(k)], 1e-4) << "pixel " << i << " channel " << k;
    }
    EXPECT_GT(covered, ground);
}

TEST(PicturePeers, PeersVAtTheAovPositions) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene scene = leafOverGround();
    const render::RenderedImage complete = renderBaseline(scene, render::Terms::Complete);
    picture::PeerRun run;
    std::string error;
    ASSERT_TRUE(picture::peerVisibilities(*test::testHost(), scene, complete.aov, kLight, 256, {"shadow_map_pcf", "opacity_shadow_maps_16"}, true, 1,
                                          &run, &error))
        << error;
    ASSERT_EQ(run.rows.size(), 3u);
    EXPECT_EQ(run.rows[2].name, "exact");
    const std::vector<float>&pcf = run.rows[0].v, &slices = run.rows[1].v, &exact = run.rows[2].v;
    size_t inShadow = 0, besideIt = 0, onLeaf = 0;
    for (size_t i = 0; i < pcf.size(); ++i) {
        const float surface = complete.aov.position[i * 4 + 3];
        const glm::dvec3 p(complete.aov.position[i * 4], complete.aov.position[i * 4 + 1], complete.aov.position[i * 4 + 2]);
        if (surface == 1.f) {
            ++onLeaf;
            ASSERT_EQ(exact[i], 1.f) << "nothing lies between the leaf and the light, pixel " << i;
            continue;
        }
        if (surface != 3.f) continue;
        // Three of the 256 texels (2.8 cm) from the shadow's edge: PCF's 3x3 and the bias stay inside.
        const int shadow = inLeafShadow(p, 0.1);
        if (shadow < 0) continue;
        (shadow ? inShadow : besideIt) += 1;
        const float expected = shadow ? kLeafTransparency : 1.f;
        ASSERT_NEAR(exact[i], expected, 1e-6) << "pixel " << i;
        ASSERT_NEAR(slices[i], expected, 0.02) << "pixel " << i;
        ASSERT_EQ(pcf[i], shadow ? 0.f : 1.f) << "pixel " << i;
    }
    EXPECT_GT(inShadow, 50u);
    EXPECT_GT(besideIt, 500u);
    EXPECT_GT(onLeaf, 50u);

    // The physical leaf: no straight light through the lamina (no holes here), so the shadow is 0.
    picture::PeerRun physical;
    ASSERT_TRUE(picture::peerVisibilities(*test::testHost(), scene, complete.aov, kLight, 256, {"opacity_shadow_maps_16"}, false, 1, &physical,
                                          &error))
        << error;
    for (size_t i = 0; i < pcf.size(); ++i) {
        const glm::dvec3 p(complete.aov.position[i * 4], complete.aov.position[i * 4 + 1], complete.aov.position[i * 4 + 2]);
        if (complete.aov.position[i * 4 + 3] != 3.f || inLeafShadow(p, 0.1) != 1) continue;
        ASSERT_EQ(physical.rows[1].v[i], 0.f) << "pixel " << i;
        ASSERT_NEAR(physical.rows[0].v[i], 0.f, 1e-3) << "pixel " << i;
    }
}
