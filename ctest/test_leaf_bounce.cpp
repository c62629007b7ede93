// The leaf-to-leaf light of the bake (canopy::leafBounceField, SceneBakeSettings::leafBounce;
// docs/bake.md, "The leaf-to-leaf light") against answers derived here, not from the implementation:
//   * two facing layers under a uniform sky (the adding solution of one-dimensional diffuse
//     transport, whose two-layer case the mean field reproduces exactly): the outer sides
//     show (R_2 + T_2) I, the inner ones R E_in + T I with E_in = T I / (1 - R);
//   * a slab of n layers: the bake's L against the transport solution's mean inner irradiance;
//   * a homogeneous crown (every side open by the same v): E = I v / (1 - rho (1 - v));
//   * the paper's form untouched with the switch off, and no light made from nothing.
// CPU only: the counts are given (ambientFromCounts), as the bake's count pass would give them.
#include <canopy/ambient.h>
#include <canopy/scene_bake.h>

#include <gtest/gtest.h>

#include "slab_transport.h"

#include <cmath>
#include <vector>

namespace {

using namespace canopy;

// Two horizontal unit squares 0.5 apart, one leaf each: leaf 1 on top. Their fronts face +y.
scene::Scene twoLayers(glm::vec3 colour, float transparency) {
    scene::Scene s;
    s.source = "test(two layers)";
    scene::Material m;
    m.baseColor = glm::vec4(colour, 1.f);
    m.transparency = transparency;
    s.materials.push_back(m);
    scene::Primitive p;
    p.name = "layers";
    p.surface = scene::SurfaceClass::Foliage;
    p.material = 0;
    for (int layer = 0; layer < 2; ++layer) {
        const float y = layer == 0 ? 1.f : 0.5f;
        const uint32_t base = uint32_t(p.positions.size());
        for (glm::vec3 c : {glm::vec3(0, y, 0), glm::vec3(0, y, -1), glm::vec3(1, y, -1), glm::vec3(1, y, 0)}) {
            p.positions.push_back(c);
            p.normals.push_back({0, 1, 0});
            p.leafIds.push_back(uint32_t(layer + 1));
        }
        // Counter-clockwise seen from +y: the front faces up.
        for (uint32_t i : {0u, 3u, 2u, 0u, 2u, 1u}) p.indices.push_back(base + i);
        s.leaves.push_back({0, uint32_t(2 * layer), 2, transparency});
    }
    s.primitives.push_back(p);
    return s;
}

// The bake's counts for the two layers: each leaf's outer side sees all of its sky (V = V0 = its
// area over the texel area), its inner side none (the other layer covers its only view axis).
struct Baked {
    glm::dvec3 topFront, topBack, bottomFront, bottomBack;
};
Baked bake(const scene::Scene& source, bool leafBounce) {
    scene::Scene s = source;
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(s, true);
    BakeFraming framing{};
    framing.texelArea = 0.01;
    const std::vector<uint32_t> counts = {100, 0, 0, 100};   // leaf 1: front, back; leaf 2: front, back
    scene::SceneBakeSettings settings;
    settings.ambientColor = glm::dvec3(0.22, 0.25, 0.30);
    settings.leafBounce = leafBounce;
    scene::SceneBakeResult result;
    std::string error;
    EXPECT_EQ(scene::ambientFromCounts(s, geometry, counts, framing, settings, &result, &error), Result::Success) << error;
    if (result.terms.size() != 2) return {};
    return {result.terms[0].front, result.terms[0].back, result.terms[1].front, result.terms[1].back};
}

void expectNear3(const glm::dvec3& got, const glm::dvec3& want, double tolerance, const char* what) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], tolerance) << what << " channel " << c;
}

TEST(LeafBounce, TwoFacingLayersUnderTheSkyGiveTheAddingSolution) {
    // R = T = C t with t = 1 (R != T: OnAddsOnlyToTheBlockedSides).
    const glm::dvec3 c(0.40, 0.30, 0.20), sky(0.22, 0.25, 0.30);
    const Baked b = bake(twoLayers(glm::vec3(c), 1.f), true);
    for (int ch = 0; ch < 3; ++ch) {
        const double r = c[ch], t = c[ch];
        // Adding solution for two layers: R_2 = R + T^2 R / (1 - R^2), T_2 = T^2 / (1 - R^2).
        const double r2 = r + t * t * r / (1 - r * r), t2 = t * t / (1 - r * r);
        const double outer = (r2 + t2) * sky[ch];
        // Between the layers, lit from above and below alike: E_in = T I (1 + R) / (1 - R^2).
        const double inner = t * sky[ch] * (1 + r) / (1 - r * r);
        const double innerShown = r * inner + t * sky[ch];
        EXPECT_NEAR(b.topFront[ch], outer, 1e-7) << "the top layer's sky side, channel " << ch;
        EXPECT_NEAR(b.bottomBack[ch], outer, 1e-7) << "the bottom layer's open side, channel " << ch;
        EXPECT_NEAR(b.topBack[ch], innerShown, 1e-7) << "the top layer's inner side, channel " << ch;
        EXPECT_NEAR(b.bottomFront[ch], innerShown, 1e-7) << "the bottom layer's inner side, channel " << ch;
    }
}

TEST(LeafBounce, TheTextureIsPartOfTheAlbedoThatBounces) {
    // A white factor over a uniform texture of linear colour k bounces as a leaf of colour k; A keeps
    // the factor's convention (the renderer multiplies it by the texture), so A x k is the adding
    // solution of two layers of R = T = k (t = 1). sRGB 170 decodes to 0.402 (the glTF curve): R + T = 0.80, under the clamp.
    scene::Scene s = twoLayers(glm::vec3(1.f), 1.f);
    s.textures.push_back({"uniform", 1, 1, {170, 170, 170, 255}});
    s.materials[0].baseColorTexture = 0;
    const double k = std::pow((170 / 255.0 + 0.055) / 1.055, 2.4), sky = 0.25;
    scene::Scene plain = twoLayers(glm::vec3(float(k)), 1.f);
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(s, true);
    BakeFraming framing{};
    framing.texelArea = 0.01;
    scene::SceneBakeSettings settings;
    settings.ambientColor = glm::dvec3(sky);
    settings.leafBounce = true;
    scene::SceneBakeResult textured;
    std::string error;
    ASSERT_EQ(scene::ambientFromCounts(s, geometry, {100, 0, 0, 100}, framing, settings, &textured, &error), Result::Success) << error;
    const double r2 = k + k * k * k / (1 - k * k), t2 = k * k / (1 - k * k);
    EXPECT_NEAR(textured.terms[0].front.y * k, (r2 + t2) * sky, 1e-6) << "the top layer's sky side";
    EXPECT_NEAR(textured.terms[0].back.y * k, k * k * sky * (1 + k) / (1 - k * k) + k * sky, 1e-6) << "its inner side";
    // The sun's gain is the plain leaf's of colour k.
    ASSERT_EQ(scene::ambientFromCounts(plain, scene::buildCanopyGeometry(plain, true), {100, 0, 0, 100}, framing, settings, nullptr, &error),
              Result::Success)
        << error;
    EXPECT_NEAR(s.leafBounce.gain.y, plain.leafBounce.gain.y, 1e-6);
}

TEST(LeafBounce, TheSunsGainGivesTwoFacingLayersTheAddingSolution) {
    // The sun lights the top layer's upper side with D (one side of four): the mean first-scatter
    // irradiance over the sides is D / 4. One-dimensional transport (R = T = r): the light between
    // the layers reaches the bottom layer's upper side as T D / (1 - R^2) and the top layer's lower
    // side as R T D / (1 - R^2), T D / (1 - R) together. The mean field gives each inner side its
    // blocked share (all of it) of gain x D / 4: together 2 gain D / 4, which must be that total.
    const glm::dvec3 c(0.40, 0.30, 0.20);
    scene::Scene s = twoLayers(glm::vec3(c), 1.f);
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(s, true);
    BakeFraming framing{};
    framing.texelArea = 0.01;
    scene::SceneBakeSettings settings;
    settings.leafBounce = true;
    std::string error;
    ASSERT_EQ(scene::ambientFromCounts(s, geometry, {100, 0, 0, 100}, framing, settings, nullptr, &error), Result::Success) << error;
    ASSERT_TRUE(s.leafBounce.valid);
    for (int ch = 0; ch < 3; ++ch) {
        const double r = c[ch], direct = 1.0;
        EXPECT_NEAR(2.0 * s.leafBounce.gain[ch] * direct / 4.0, r * direct / (1 - r), 1e-6) << "channel " << ch;
        EXPECT_NEAR(s.leafBounce.sky[ch], settings.ambientColor[ch], 1e-6) << "channel " << ch;
    }
    // Off: no record, the renderer's crown_neighbours stays off.
    settings.leafBounce = false;
    ASSERT_EQ(scene::ambientFromCounts(s, geometry, {100, 0, 0, 100}, framing, settings, nullptr, &error), Result::Success) << error;
    EXPECT_FALSE(s.leafBounce.valid);
}

TEST(LeafBounce, TheSunsGainWithEverySideLitIsTheTransportSolution) {
    // The gain's own case: a source lighting every side of two facing layers with the same D (the
    // mean field's assumption about the first scatter), the physical leaf (R = C, T = t C, R != T).
    // Into the gap each leaf sends T D from its outer side and R D from its inner one; there each inner
    // side gets E_in = (R + T) D + R E_in, E_in = rho D / (1 - R): gain x D. (Weighting every side
    // alike gave 2 rho / (2 - rho): 0.96 instead of 1.30 in green.)
    const glm::dvec3 c(0.25, 0.50, 0.15);
    const double t = 0.3;
    std::vector<BounceLeaf> leaves;
    for (int layer = 0; layer < 2; ++layer) {
        const BounceSide open{glm::dvec3(0.0), 1.0, c, t * c}, blocked{glm::dvec3(0.0), 0.0, c, t * c};
        leaves.push_back(layer == 0 ? BounceLeaf{open, blocked, 1.0} : BounceLeaf{blocked, open, 1.0});
    }
    const LeafBounceField field = leafBounceField(leaves);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(field.gain[ch], c[ch] * (1 + t) / (1 - c[ch]), 1e-12) << "channel " << ch;
}

TEST(LeafBounce, OffKeepsThePapersEq3) {
    const glm::dvec3 c(0.25, 0.50, 0.15), sky(0.22, 0.25, 0.30);
    const double t = 0.3;
    const Baked b = bake(twoLayers(glm::vec3(c), float(t)), false);
    // Eq. 3: A = C I (V/V0)^n + t C I' (V'/V0)^n, nothing from the other layer.
    expectNear3(b.topFront, c * sky, 1e-7, "top front");
    expectNear3(b.topBack, t * c * sky, 1e-7, "top back");
    expectNear3(b.bottomFront, t * c * sky, 1e-7, "bottom front");
    expectNear3(b.bottomBack, c * sky, 1e-7, "bottom back");
}

TEST(LeafBounce, OnAddsOnlyToTheBlockedSides) {
    // The physical leaf (R = C, T = t C, R != T): the mean field seen through the blocked sides is the
    // adding solution between the layers, E_in = T I / (1 - R) (each inner side lit by the sky through
    // its leaf and by the other inner side); the blocked inner side shows R E_in on top of Eq. 3, the
    // open side T E_in through the leaf. (Weighting every side alike gave rho I / (2 - rho), 0.48 I
    // instead of 0.30 I in green.)
    const glm::dvec3 c(0.25, 0.50, 0.15), sky(0.22, 0.25, 0.30);
    const double t = 0.3;
    const Baked off = bake(twoLayers(glm::vec3(c), float(t)), false);
    const Baked on = bake(twoLayers(glm::vec3(c), float(t)), true);
    for (int ch = 0; ch < 3; ++ch) {
        const double inner = t * c[ch] * sky[ch] / (1 - c[ch]);
        EXPECT_NEAR(on.topBack[ch] - off.topBack[ch], c[ch] * inner, 1e-7) << ch;
        EXPECT_NEAR(on.topFront[ch] - off.topFront[ch], t * c[ch] * inner, 1e-7) << ch;
        EXPECT_NEAR(on.bottomFront[ch] - off.bottomFront[ch], c[ch] * inner, 1e-7) << ch;
        EXPECT_NEAR(on.bottomBack[ch] - off.bottomBack[ch], t * c[ch] * inner, 1e-7) << ch;
    }
}

// A uniform slab of n facing layers under the sky from above and below (each layer sees only its two
// neighbours; the outer sides see only sky): the mean irradiance on the inner sides, weighted as leaves
// see them, from the exact one-dimensional transport (solved here by Gauss-Seidel over the layers' flux
// between each pair), against the bake's L for the counts such a slab gives (each inner side blocked,
// each outer side open).
TEST(LeafBounce, AUniformSlabsInnerLightIsTheTransportSolutionsMean) {
    const double r = 0.5, t = 0.15, sky = 1.0;  // the default tree's green: R = C, T = 0.3 C
    for (int n : {2, 3, 5}) {
        const std::vector<double> sides = test::slabSideIrradiance(n, r, t, sky);
        double inner = 0.0;
        for (int s = 1; s < 2 * n - 1; ++s) inner += sides[size_t(s)];   // all but the two facing the sky
        inner /= 2.0 * (n - 1);  // the 2 (n - 1) inner sides, each blocked whole
        std::vector<BounceLeaf> leaves(static_cast<size_t>(n));
        for (int k = 0; k < n; ++k) {
            const bool top = k == 0, bottom = k == n - 1;
            const BounceSide up{glm::dvec3(top ? sky : 0.0), top ? 1.0 : 0.0, glm::dvec3(r), glm::dvec3(t)};
            const BounceSide down{glm::dvec3(bottom ? sky : 0.0), bottom ? 1.0 : 0.0, glm::dvec3(r), glm::dvec3(t)};
            leaves[size_t(k)] = {up, down, 1.0};
        }
        const double baked = leafBounceField(leaves).radiance.x;
        // Two layers: exact. More: one L for every inner side (the middle ones are darker than those next
        // to the sky) is 3.7 % under the mean for 3 layers, 1.0 % over for 5; weighting every side alike
        // gave 2.1x and 2.8x.
        if (n == 2) {
            EXPECT_NEAR(baked, inner, 1e-9) << "two layers: the mean field is exact";
        }
        EXPECT_NEAR(baked / inner, 1.0, 0.05) << n << " layers: baked " << baked << ", transport " << inner;
    }
}

TEST(LeafBounce, HomogeneousCrownIsSelfConsistent) {
    // Every side open by v: E = I v + (1 - v) rho E, so L = rho E = rho I v / (1 - rho (1 - v)).
    const glm::dvec3 sky(0.2, 0.3, 0.4), r(0.3, 0.4, 0.2), t(0.1, 0.2, 0.05);
    for (double v : {0.0, 0.2, 0.7, 1.0}) {
        std::vector<BounceLeaf> leaves(50);
        for (size_t i = 0; i < leaves.size(); ++i) {
            const BounceSide side{sky * v, v, r, t};
            leaves[i] = {side, side, 0.01 * double(i + 1)};
        }
        const glm::dvec3 rho = r + t;
        expectNear3(leafBounceField(leaves).radiance, rho * sky * v / (1.0 - rho * (1.0 - v)), 1e-12, "L");
    }
}

TEST(LeafBounce, MakesNoLightAndNoNaN) {
    // Bright leaves (R + T > 1) are clamped to kMaxBounceAlbedo: a closed crown (v = 0) gets nothing.
    std::vector<BounceLeaf> closed(3, BounceLeaf{{glm::dvec3(0.0), 0.0, glm::dvec3(0.9), glm::dvec3(0.9)},
                                                 {glm::dvec3(0.0), 0.0, glm::dvec3(0.9), glm::dvec3(0.9)}, 1.0});
    expectNear3(leafBounceField(closed).radiance, glm::dvec3(0.0), 0.0, "closed");
    // All open: L = rho I (the sides see only sky), with rho at the clamp.
    std::vector<BounceLeaf> open(2, BounceLeaf{{glm::dvec3(1.0), 1.0, glm::dvec3(0.9), glm::dvec3(0.9)},
                                               {glm::dvec3(1.0), 1.0, glm::dvec3(0.9), glm::dvec3(0.9)}, 1.0});
    expectNear3(leafBounceField(open).radiance, glm::dvec3(kMaxBounceAlbedo), 1e-12, "open");
    // No leaves, no area, non-finite inputs: 0, never NaN.
    expectNear3(leafBounceField({}).radiance, glm::dvec3(0.0), 0.0, "none");
    BounceLeaf bad{{glm::dvec3(NAN), NAN, glm::dvec3(INFINITY), glm::dvec3(-1.0)}, {}, NAN};
    expectNear3(leafBounceField(std::vector<BounceLeaf>{bad}).radiance, glm::dvec3(0.0), 0.0, "bad");
}

}  // namespace
