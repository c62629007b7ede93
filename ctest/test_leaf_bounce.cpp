// The leaf-to-leaf light of the bake (canopy::leafBounceField, SceneBakeSettings::leafBounce;
// docs/bake.md, "The leaf-to-leaf light") against answers derived here, not from the implementation:
//   * two facing layers under a uniform sky (the adding solution of one-dimensional diffuse
//     transport, whose two-layer case the mean field reproduces exactly when R = T): the outer sides
//     show (R_2 + T_2) I, the inner ones R E_in + T I with E_in = T I / (1 - R);
//   * a homogeneous crown (every side open by the same v): E = I v / (1 - rho (1 - v));
//   * the paper's form untouched with the switch off, and no light made from nothing.
// CPU only: the counts are given (ambientFromCounts), as the bake's count pass would give them.
#include <canopy/ambient.h>
#include <canopy/scene_bake.h>

#include <gtest/gtest.h>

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
    // R = T = C t with t = 1: the case where the mean field is exact.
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
    const glm::dvec3 c(0.25, 0.50, 0.15), sky(0.22, 0.25, 0.30);
    const double t = 0.3;
    const Baked off = bake(twoLayers(glm::vec3(c), float(t)), false);
    const Baked on = bake(twoLayers(glm::vec3(c), float(t)), true);
    // L = rho I / (2 - rho) (one open, one blocked side per leaf, rho = C (1 + t)); the blocked
    // inner side shows R L, the open side T L through the leaf.
    for (int ch = 0; ch < 3; ++ch) {
        const double rho = c[ch] * (1 + t), radiance = rho * sky[ch] / (2 - rho);
        EXPECT_NEAR(on.topBack[ch] - off.topBack[ch], c[ch] * radiance, 1e-7) << ch;
        EXPECT_NEAR(on.topFront[ch] - off.topFront[ch], t * c[ch] * radiance, 1e-7) << ch;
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
