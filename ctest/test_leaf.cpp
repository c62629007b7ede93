// The physical leaf through the scene renderer's actual GPU shading (scene_main.frag, leaf_model = 1),
// against analytic answers computed here, never against the renderer's own output:
//  * a single leaf: the side turned to the sun shows R E cos / pi = C colour cos, the other side
//    T E cos / pi = t C colour cos (Canopy's units: a lit Lambert surface is C colour cos); the
//    paper's leaf keeps Eq. 6's (1 + e^{-2s}) C on the lit side;
//  * a slab of n leaf layers under an oblique sun: the top layer shows colour cos R_n, the bottom
//    layer's underside colour cos T_n, with R_n, T_n from the adding recurrence of one-dimensional
//    diffuse transport (R_{k+1} = R_k + T_k^2 R / (1 - R_k R), T_{k+1} = T_k T / (1 - R_k R));
//  * the ground under n layers: g colour cos T_n / (1 - R_n g) (the light bounced between the ground
//    and the slab included), nothing straight through the lamina.
// The closed form the shader evaluates (canopyStack) is exact for a uniform slab, so the tolerance is
// the GPU's float arithmetic and the 8-bit-free float readback: 2e-3 absolute on values up to ~0.6.
#include <canopy/scene.h>

#include <cmath>

#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

using test::quadPrimitive;

const glm::vec3 kLeafColour(0.25f, 0.5f, 0.15f);
constexpr float kTransmission = 0.4f;
const glm::vec3 kGroundColour(0.5f, 0.4f, 0.3f);
// The sun 36.87 degrees off the vertical: cos = 0.8 on horizontal leaves and ground.
const glm::vec3 kSunTravel(0.6f, -0.8f, 0.f);
constexpr float kCos = 0.8f;

// n horizontal leaf layers, 12 x 12 m, at y = 1 + 0.4 k, each leaf of colour C and t = kTransmission;
// a ground (receiver, 16 x 16 m) at y = 0 when asked.
scene::Scene slab(int layers, bool ground) {
    scene::Scene s;
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(kLeafColour, 1.f);
    leaf.doubleSided = true;
    leaf.transparency = kTransmission;
    scene::Material soil;
    soil.name = "ground";
    soil.baseColor = glm::vec4(kGroundColour, 1.f);
    s.materials = {leaf, soil};
    for (int k = 0; k < layers; ++k) {
        scene::Primitive p = quadPrimitive("layer", scene::SurfaceClass::Foliage, 0, {-6, 1.f + 0.4f * float(k), 6}, {12, 0, 0}, {0, 0, -12});
        p.leafIds.assign(4, uint32_t(k + 1));
        s.leaves.push_back({uint32_t(s.primitives.size()), 0, 2, kTransmission});
        s.primitives.push_back(p);
    }
    if (ground) s.primitives.push_back(quadPrimitive("ground", scene::SurfaceClass::Receiver, 1, {-8, 0, 8}, {16, 0, 0}, {0, 0, -16}));
    return s;
}

// The renderer's defaults (Canopy, the physical leaf, the stepped model) with the direct term alone,
// looking from `eye` at `target` (the centre pixel).
render::RenderSettings directView(glm::vec3 eye, glm::vec3 target) {
    render::RenderSettings s;
    s.width = 32, s.height = 24;
    s.terms = render::Terms::Direct;
    s.lightDirection = kSunTravel;
    s.lightMapSize = 256;
    s.cameraPosition = eye;
    s.cameraTarget = target;
    return s;
}

glm::vec3 centrePixel(const scene::Scene& scene, const render::RenderSettings& settings) {
    render::RenderedImage img;
    std::string error;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, settings, &img, nullptr, &error)) << error;
    if (img.rgba.size() != size_t(settings.width) * settings.height * 4) return glm::vec3(-1.f);
    const float* p = &img.rgba[(size_t(settings.height / 2) * settings.width + settings.width / 2) * 4];
    return {p[0], p[1], p[2]};
}

void expectNear(glm::vec3 actual, glm::vec3 expected, float tolerance, const std::string& what) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(actual[c], expected[c], tolerance) << what << ", channel " << c;
}

// The adding recurrence for n layers of reflectance R and transmittance T, per channel.
void addLayers(int n, glm::dvec3 R, glm::dvec3 T, glm::dvec3* Rn, glm::dvec3* Tn) {
    *Rn = glm::dvec3(0.0);
    *Tn = glm::dvec3(1.0);
    for (int k = 0; k < n; ++k) {
        const glm::dvec3 bounce = 1.0 / (1.0 - *Rn * R);
        *Rn = *Rn + *Tn * *Tn * R * bounce;
        *Tn = *Tn * T * bounce;
    }
}

}  // namespace

TEST(PhysicalLeaf, SingleLeafReflectsCAndTransmitsTC) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene one = slab(1, false);
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    // Above the leaf: its lit side, R = C.
    expectNear(centrePixel(one, directView({1.5f, 6.f, 0.7f}, {0.f, 1.f, 0.f})), kLeafColour * sun * kCos, 2e-3f, "lit side");
    // Below it: the side away from the sun, T = t C.
    expectNear(centrePixel(one, directView({1.5f, -3.f, 0.7f}, {0.f, 1.f, 0.f})), kTransmission * kLeafColour * sun * kCos, 2e-3f,
               "unlit side");
    // The paper's leaf stays: Eq. 6's lit side (1 + e^{-s_i} e^{-s_o}) C, s_i = s_o = 0.5 (Material::thickness).
    render::RenderSettings paper = directView({1.5f, 6.f, 0.7f}, {0.f, 1.f, 0.f});
    paper.leafModel = render::LeafModel::Paper;
    expectNear(centrePixel(one, paper), (1.f + std::exp(-1.f)) * kLeafColour * sun * kCos, 2e-3f, "paper's lit side");
}

TEST(PhysicalLeaf, SlabOfLayersAgainstTheAddingSolution) {
    CANOPY_REQUIRE_DEVICE();
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * glm::dvec3(kLeafColour);
    for (int n : {2, 4}) {
        const scene::Scene layers = slab(n, false);
        glm::dvec3 Rn, Tn;
        addLayers(n, R, T, &Rn, &Tn);
        const float top = 1.f + 0.4f * float(n - 1);
        expectNear(centrePixel(layers, directView({1.5f, top + 5.f, 0.7f}, {0.f, top, 0.f})), glm::vec3(Rn) * sun * kCos, 2e-3f,
                   "above " + std::to_string(n) + " layers");
        expectNear(centrePixel(layers, directView({1.5f, -3.f, 0.7f}, {0.f, 1.f, 0.f})), glm::vec3(Tn) * sun * kCos, 2e-3f,
                   "below " + std::to_string(n) + " layers");
        // Without the scattered light the top layer shows its own reflection alone.
        render::RenderSettings single = directView({1.5f, top + 5.f, 0.7f}, {0.f, top, 0.f});
        single.crownScatter = false;
        expectNear(centrePixel(layers, single), kLeafColour * sun * kCos, 2e-3f, "above, crown_scatter off");
    }
}

TEST(PhysicalLeaf, GroundUnderLayersGetsTheDiffuseTransmission) {
    CANOPY_REQUIRE_DEVICE();
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * glm::dvec3(kLeafColour), g(kGroundColour);
    for (int n : {1, 3}) {
        const scene::Scene layers = slab(n, true);
        glm::dvec3 Rn, Tn;
        addLayers(n, R, T, &Rn, &Tn);
        const glm::vec3 expected = kGroundColour * sun * kCos * glm::vec3(Tn / (1.0 - Rn * g));
        // From between the ground and the slab, looking down at the ground's centre.
        const render::RenderSettings view = directView({1.5f, 0.6f, 0.7f}, {0.f, 0.f, 0.f});
        expectNear(centrePixel(layers, view), expected, 2e-3f, "ground under " + std::to_string(n) + " layers");
        // Without the crown's transmission nothing reaches it: the lamina passes nothing straight.
        render::RenderSettings dark = view;
        dark.crownTransmission = false;
        expectNear(centrePixel(layers, dark), glm::vec3(0.f), 2e-3f, "ground, crown_transmission off");
    }
}

// crown_neighbours (glsl/canopy_crown_bounce.glsl): a leaf gets the crown's mean-field scattered sun
// through the blocked part of its sky, [(1 - v_f) + t (1 - v_b)] x gain x d, with d the crown's mean
// first-scatter irradiance per side (the sphere of the foliage's box intercepting pi r^2 (1 - e^{-P /
// pi r^2}) of the beam, over 2 x the leaf area) and gain the bake's (test_leaf_bounce checks it against
// the adding solution). Here one leaf carries a baked ambient made, by Eq. 3 and the leaf-to-leaf
// light's definition, from chosen v_f, v_b and L: the shader must find the blocked share back from it.
// One leaf has no stack of its own, so crown_scatter adds nothing and the term is all of the change.
TEST(PhysicalLeaf, NeighboursGiveEachSideItsBlockedShareOfTheCrownsScatteredSun) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene one = slab(1, false);
    const glm::dvec3 c(kLeafColour), sky(render::RenderSettings{}.ambientColor), radiance = 0.1 * sky;
    const double t = kTransmission, openFront = 0.3, openBack = 0.6, gain = 2.0;
    // A of each side: the sky through the open part, the leaves' L through the blocked part, R of its
    // own side and T of the other's.
    const auto shown = [&](double own, double other) { return c * (sky * own + radiance * (1 - own)) + t * c * (sky * other + radiance * (1 - other)); };
    scene::Primitive& leaf = one.primitives[0];
    leaf.ambientFront.assign(leaf.positions.size(), glm::vec3(shown(openFront, openBack)));
    leaf.ambientBack.assign(leaf.positions.size(), glm::vec3(shown(openBack, openFront)));
    leaf.visibility.assign(leaf.positions.size(), glm::vec2(0.f));
    one.leafBounce = {true, glm::vec3(sky), glm::vec3(radiance), glm::vec3(float(gain))};
    // The sphere of the leaf's box (12 x 0 x 12: radius 4), the leaf's projected area 144 cos.
    const double section = 3.14159265358979323846 * 16.0, projected = 144.0 * kCos;
    const double firstScatter = section * (1.0 - std::exp(-projected / section)) / (2.0 * 144.0);
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    struct Side {
        const char* name;
        glm::vec3 eye;
        double direct, share;
    };
    for (const Side& side : {Side{"the lit (front) side", {1.5f, 6.f, 0.7f}, kCos, (1 - openFront) + t * (1 - openBack)},
                             Side{"the unlit (back) side", {1.5f, -3.f, 0.7f}, t * kCos, (1 - openBack) + t * (1 - openFront)}}) {
        const render::RenderSettings view = directView(side.eye, {0.f, 1.f, 0.f});
        const glm::vec3 expected = kLeafColour * sun * float(side.direct + side.share * gain * firstScatter);
        expectNear(centrePixel(one, view), expected, 2e-3f, side.name);
        render::RenderSettings off = view;
        off.crownNeighbours = false;
        expectNear(centrePixel(one, off), kLeafColour * sun * float(side.direct), 2e-3f, std::string(side.name) + ", crown_neighbours off");
    }
}
