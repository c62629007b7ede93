// The physical leaf through the scene renderer's actual GPU shading (scene_main.frag, leaf_model = 1),
// against analytic answers computed here, never against the renderer's own output:
//  * a single leaf: the side turned to the sun shows R E cos / pi = C colour cos, the other side
//    T E cos / pi = t C colour cos (Canopy's units: a lit Lambert surface is C colour cos); the
//    paper's leaf keeps Eq. 6's (1 + e^{-2s}) C on the lit side;
//  * a slab of n leaf layers under an oblique sun: the top layer shows colour cos R_n, the bottom
//    layer's underside colour cos T_n, with R_n, T_n from the adding recurrence of one-dimensional
//    diffuse transport (R_{k+1} = R_k + T_k^2 R / (1 - R_k R), T_{k+1} = T_k T / (1 - R_k R));
//  * the ground under n layers: g colour cos T_n / (1 - R_n g) (the light bounced between the ground
//    and the slab included), nothing straight through the lamina;
//  * sky occlusion: receivers outside and inside a crown that is a sphere of foliage (radius r, n leaves
//    on a ray through it on average) see the constant sky times 1 - F (1 - T_n): F the cosine-weighted
//    part of the hemisphere the sphere covers, integrated here over the hemisphere by ray casts against
//    the sphere (the shader uses the closed form (r/d)^2 cos), T_n from the adding recurrence (whole n:
//    n = 4 outside, 3 at the crown's centre, 3/4 of 4 leaves per radius).
// The closed form the shader evaluates (canopyStack) is exact for a uniform slab, so the tolerance is
// the GPU's float arithmetic and the 8-bit-free float readback: 2e-3 absolute on values up to ~0.6.
#include <canopy/leaf_neighbours.h>
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <tuple>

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

// The crown of the sky-occlusion cases: horizontal leaves filling the box [-1, 1]^3 about kCrownCentre
// (the renderer's crown sphere: the box's centre, the mean of its half extents, r = 1) with one-sided
// area 8 pi r^2 (so 4 leaves on a ray through the sphere on average: half the area over pi r^2): six
// 2 x 2 m leaves and one smaller. None lies between y = 1.45 and 2.15, where the crown's inner receiver
// (a 0.3 m wooden plate at the centre) is seen from above. The ground (16 x 16 m) at y = 0.
// Its leaves transmit much (T = 0.9 C, R = C), so that the sky through 3 of them is well above the
// tolerance: C (0.5, 0.45, 0.4) gives T_3 = 0.178, 0.110, 0.068.
const glm::vec3 kCrownCentre(0.f, 1.6f, 0.f);
const glm::vec3 kCrownLeafColour(0.5f, 0.45f, 0.4f);
constexpr float kCrownTransmission = 0.9f;
constexpr float kCrownRadius = 1.f;
constexpr int kLeavesOnRay = 4;

// instanced: the leaves as a tree asset (instance set 0, object space about the origin) drawn once at
// kCrownCentre, as a forest's are, and no plate.
scene::Scene sphericalCrown(bool instanced = false) {
    scene::Scene s = slab(0, true);
    s.materials[0].baseColor = glm::vec4(kCrownLeafColour, 1.f);
    s.materials[0].transparency = kCrownTransmission;
    const double partialArea = 8.0 * 3.14159265358979323846 - 6.0 * 4.0;
    const float partial = float(std::sqrt(partialArea));
    const float heights[7] = {0.6f, 0.8f, 1.f, 1.2f, 1.4f, 2.2f, 2.6f};
    for (int k = 0; k < 7; ++k) {
        const float side = k == 3 ? partial : 2.f;
        const float y = instanced ? heights[k] - kCrownCentre.y : heights[k];
        scene::Primitive p = quadPrimitive("leaf", scene::SurfaceClass::Foliage, 0, {-0.5f * side, y, 0.5f * side}, {side, 0, 0}, {0, 0, -side});
        if (instanced) p.instanceSet = 0;
        p.leafIds.assign(4, uint32_t(k + 1));
        s.leaves.push_back({uint32_t(s.primitives.size()), 0, 2, kCrownTransmission});
        s.primitives.push_back(p);
    }
    if (instanced) {
        s.instanceSets.push_back({"crown", {glm::translate(glm::mat4(1.f), kCrownCentre)}});
        return s;
    }
    s.primitives.push_back(quadPrimitive("plate", scene::SurfaceClass::Occluder, 1, kCrownCentre + glm::vec3(-0.15f, 0.f, 0.15f),
                                         {0.3f, 0, 0}, {0, 0, -0.3f}));
    return s;
}

// The cosine-weighted fraction of the upper hemisphere over point p (normal +y) whose rays meet the
// sphere: the hemisphere's cosine-weighted directions on a 1024 x 1024 grid (Malley's method), each
// cast against the sphere.
double coveredSkyFraction(glm::dvec3 p, glm::dvec3 centre, double radius) {
    constexpr int kSteps = 1024;
    const glm::dvec3 offset = centre - p;
    const double c = glm::dot(offset, offset) - radius * radius;
    long hits = 0;
    for (int i = 0; i < kSteps; ++i) {
        for (int j = 0; j < kSteps; ++j) {
            const double u = (i + 0.5) / kSteps, phi = 2.0 * 3.14159265358979323846 * (j + 0.5) / kSteps;
            const glm::dvec3 d(std::sqrt(u) * std::cos(phi), std::sqrt(1.0 - u), std::sqrt(u) * std::sin(phi));
            const double b = glm::dot(d, offset);  // the ray p + s d meets the sphere where s^2 - 2 b s + c = 0
            hits += b > 0.0 && b * b >= c ? 1 : 0;
        }
    }
    return double(hits) / (double(kSteps) * kSteps);
}

// The renderer's defaults with the ambient term alone (the constant sky), looking at `target`.
render::RenderSettings skyView(glm::vec3 eye, glm::vec3 target) {
    render::RenderSettings s = directView(eye, target);
    s.terms = render::Terms::Ambient;
    return s;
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

// A leaf card whose NORMAL is bent away from its plane (foliage assets bend them out of the crown; the
// Quaternius tree's leaves lie at a median |cos| of 0.45 from their faces, two thirds on the other side
// of the plane): the thin lamina still reflects only the sun on the side it is seen from, with the
// plane's cosine, and transmits the sun on the other side (R = C, T = t C as for a flat leaf). The
// bent normal here is the bisector of the sun and the camera below the leaf, which the NORMAL's own
// side rule took for the lit side (C x 0.15 where t C x 0.8 is right), and from above for the unlit one.
TEST(PhysicalLeaf, BentNormalLeafLitAndTransmittedByItsPlane) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene one = slab(1, false);
    const glm::vec3 below(1.5f, -3.f, 0.7f), above(1.5f, 6.f, 0.7f), centre(0.f, 1.f, 0.f);
    const glm::vec3 bent = glm::normalize(glm::normalize(below - centre) - glm::normalize(kSunTravel));
    one.primitives[0].normals.assign(one.primitives[0].positions.size(), bent);
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    expectNear(centrePixel(one, directView(above, centre)), kLeafColour * sun * kCos, 2e-3f, "bent normal, the lit side");
    expectNear(centrePixel(one, directView(below, centre)), kTransmission * kLeafColour * sun * kCos, 2e-3f, "bent normal, the unlit side");
}

// The baked ambient (and the neighbour lists' sun) of a leaf is per side of its winding, as the bake's
// ID pass sees it (gl_FrontFacing): the side the camera sees is the winding's, whatever side of the plane
// the NORMAL points to. A leaf whose NORMAL points down (against its winding's up) shows its front's
// value from above and its back's from below.
TEST(PhysicalLeaf, BakedAmbientOfTheSideOfTheWindingSeen) {
    CANOPY_REQUIRE_DEVICE();
    scene::Scene one = slab(1, false);
    scene::Primitive& leaf = one.primitives[0];
    const glm::vec3 front(0.30f, 0.20f, 0.10f), back(0.05f, 0.10f, 0.15f);
    leaf.normals.assign(leaf.positions.size(), glm::vec3(0.f, -1.f, 0.f));
    leaf.ambientFront.assign(leaf.positions.size(), front);
    leaf.ambientBack.assign(leaf.positions.size(), back);
    leaf.visibility.assign(leaf.positions.size(), glm::vec2(0.f));
    for (const auto& [eye, expected, name] :
         {std::tuple{glm::vec3(1.5f, 6.f, 0.7f), front, "from above: the front"}, std::tuple{glm::vec3(1.5f, -3.f, 0.7f), back, "from below: the back"}}) {
        render::RenderSettings view = directView(eye, {0.f, 1.f, 0.f});
        view.terms = render::Terms::Ambient;
        expectNear(centrePixel(one, view), expected, 2e-3f, name);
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

// crown_neighbours = 2 (the bake's neighbour lists, canopy::scene::neighbourSun): two layers under a
// vertical sun. The top one takes all of it (D = 1 on its front), the lower one none; between them,
// with the layers' view factor f (12 x 12 m, 0.4 m apart: Howell's C-11), the adding solution gives the
// lower layer's front G = f T / (1 - f^2 R^2) per unit of the sun, and the shader shows C (G + t x 0):
// its V is 0 and crown_scatter is off, so the term is all of it.
double facingSquaresViewFactor(double side, double distance) {
    const double x = side / distance, x1 = std::sqrt(1 + x * x);
    return 2.0 / (3.14159265358979323846 * x * x) *
           (std::log((1 + x * x) / std::sqrt(1 + 2 * x * x)) + 2.0 * x * x1 * std::atan(x / x1) - 2.0 * x * std::atan(x));
}

// The two layers with their neighbour lists, no ambient and no V: the term alone lights the lower front.
scene::Scene twoLayersWithLists() {
    scene::Scene two = slab(2, false);
    for (scene::Primitive& p : two.primitives) {
        p.ambientFront.assign(p.positions.size(), glm::vec3(0.f));
        p.ambientBack.assign(p.positions.size(), glm::vec3(0.f));
        p.visibility.assign(p.positions.size(), glm::vec2(0.f));
    }
    auto network = std::make_shared<scene::LeafLightNetwork>();
    network->coverage = {1.0, 1.0};
    scene::LeafNeighbourSettings rays;
    rays.raysPerSide = 4096;
    network->lists = scene::leafNeighbourLists(two, network->coverage, rays);
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * R;
    network->leaves.assign(2, BounceLeaf{{glm::dvec3(0.0), 0.0, R, T}, {glm::dvec3(0.0), 0.0, R, T}, 144.0});
    const glm::vec3 sky = render::RenderSettings{}.ambientColor;
    two.leafBounce = {true, sky, 0.1f * sky, glm::vec3(1.f), network};
    return two;
}

TEST(PhysicalLeaf, NeighbourListsGiveALeafTheSunItsNeighboursScatter) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene two = twoLayersWithLists();
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * R;
    render::RenderSettings view = directView({1.5f, 1.3f, 0.7f}, {0.f, 1.f, 0.f});   // between the layers, onto the lower
    view.lightDirection = {0.f, -1.f, 0.f};
    view.crownScatter = false;
    const double f = facingSquaresViewFactor(12.0, 0.4);
    const glm::dvec3 g = f * T / (1.0 - f * f * R * R);
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    expectNear(centrePixel(two, view), kLeafColour * sun * glm::vec3(g), 2e-3f, "the lower layer's front");
    render::RenderSettings off = view;
    off.crownNeighbours = false;
    expectNear(centrePixel(two, off), glm::vec3(0.f), 2e-3f, "the lower layer's front, crown_neighbours off");
}

// A light that moves (`canopy animate` with a turning sun): a renderer made for a sun 45 degrees off
// the vertical, then given the vertical sun in its frames, shows the vertical sun's adding solution
// (the test above's G); the stream made at creation, not recomputed, holds about cos 45 of it.
TEST(PhysicalLeaf, NeighbourSunFollowsATurnedLight) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene two = twoLayersWithLists();
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * R;
    render::RenderSettings view = directView({1.5f, 1.3f, 0.7f}, {0.f, 1.f, 0.f});
    view.lightDirection = glm::normalize(glm::vec3(1.f, -1.f, 0.f));
    view.crownScatter = false;
    std::string error;
    const std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(*test::testHost(), two, view, &error);
    ASSERT_TRUE(renderer) << error;
    render::FrameParams frame;
    ASSERT_TRUE(renderer->frameFromSettings(&frame, &error)) << error;
    frame.lightDirection = {0.f, -1.f, 0.f};
    render::RenderedImage img;
    ASSERT_TRUE(renderer->renderFrame(frame, &img, nullptr, &error)) << error;
    ASSERT_EQ(img.rgba.size(), size_t(view.width) * view.height * 4);
    const float* p = &img.rgba[(size_t(view.height / 2) * view.width + view.width / 2) * 4];
    const double f = facingSquaresViewFactor(12.0, 0.4);
    const glm::dvec3 g = f * T / (1.0 - f * f * R * R);
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    expectNear({p[0], p[1], p[2]}, kLeafColour * sun * glm::vec3(g), 2e-3f, "the lower layer's front, the sun turned to the vertical");
}

// The same answers through the sun's cascades (RenderSettings::cascades, a forest's light map): the
// crown terms read the chosen layer's count on the point's texel ray.
TEST(PhysicalLeaf, SlabUnderCascadesAgainstTheAddingSolution) {
    CANOPY_REQUIRE_DEVICE();
    const glm::vec3 sun = render::RenderSettings{}.lightColor;
    const glm::dvec3 R(kLeafColour), T = double(kTransmission) * glm::dvec3(kLeafColour), g(kGroundColour);
    constexpr int n = 3;
    const scene::Scene layers = slab(n, true);
    glm::dvec3 Rn, Tn;
    addLayers(n, R, T, &Rn, &Tn);
    const float top = 1.f + 0.4f * float(n - 1);
    render::RenderSettings above = directView({1.5f, top + 5.f, 0.7f}, {0.f, top, 0.f});
    above.cascades = 3;
    expectNear(centrePixel(layers, above), glm::vec3(Rn) * sun * kCos, 2e-3f, "above 3 layers, cascades");
    render::RenderSettings ground = directView({1.5f, 0.6f, 0.7f}, {0.f, 0.f, 0.f});
    ground.cascades = 3;
    expectNear(centrePixel(layers, ground), kGroundColour * sun * kCos * glm::vec3(Tn / (1.0 - Rn * g)), 2e-3f, "ground, cascades");
}

TEST(PhysicalLeaf, SkyOcclusionOutsideAndInsideASphereOfFoliage) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene crown = sphericalCrown();
    const glm::vec3 sky = render::RenderSettings{}.ambientColor;
    const glm::dvec3 R(kCrownLeafColour), T = double(kCrownTransmission) * glm::dvec3(kCrownLeafColour);
    glm::dvec3 Rn, outsideT, insideT;
    addLayers(kLeavesOnRay, R, T, &Rn, &outsideT);
    addLayers(3 * kLeavesOnRay / 4, R, T, &Rn, &insideT);
    // The ground right under the crown (F = (r/d)^2 = 0.39) and off to the side (F = 0.095).
    for (const glm::vec3 point : {glm::vec3(0.f), glm::vec3(2.f, 0.f, 0.f)}) {
        const double covered = coveredSkyFraction(glm::dvec3(point), glm::dvec3(kCrownCentre), kCrownRadius);
        const glm::vec3 expected = kGroundColour * sky * glm::vec3(1.0 - covered * (1.0 - outsideT));
        const std::string where = "ground at x = " + std::to_string(point.x) + ", covered " + std::to_string(covered);
        expectNear(centrePixel(crown, skyView(point + glm::vec3(0.1f, 0.4f, 0.05f), point)), expected, 2e-3f, where);
        // Without the term the ground sees the whole sky (the test's own check that it separates them).
        render::RenderSettings open = skyView(point + glm::vec3(0.1f, 0.4f, 0.05f), point);
        open.skyOcclusion = false;
        expectNear(centrePixel(crown, open), kGroundColour * sky, 2e-3f, where + ", sky_occlusion off");
    }
    // The wooden plate at the crown's centre: every direction meets the crown, 3 leaves to its surface.
    const glm::vec3 expected = kGroundColour * sky * glm::vec3(insideT);
    expectNear(centrePixel(crown, skyView(kCrownCentre + glm::vec3(0.03f, 0.3f, 0.02f), kCrownCentre)), expected, 2e-3f,
               "plate at the crown's centre");
}

// A forest (instanced assets: no one crown sphere): a receiver takes the crown its sun's light-map ray
// meets, centred where the foliage on that ray has its middle. The ground point whose sun ray runs through
// the crown's centre (the leaves it meets lie symmetrically about it) sees the sphere there: its sky is
// 1 - F (1 - T_4) as outside one crown, F by ray casts. Complete terms (the forest's sky needs the sun's
// map) without crown_transmission: the point is behind 7 opaque laminae, so its direct light is 0.
TEST(PhysicalLeaf, ForestSkyOcclusionFindsTheCrownOnTheSunRay) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene forest = sphericalCrown(true);
    const glm::vec3 sky = render::RenderSettings{}.ambientColor;
    const glm::dvec3 R(kCrownLeafColour), T = double(kCrownTransmission) * glm::dvec3(kCrownLeafColour);
    glm::dvec3 Rn, Tn;
    addLayers(kLeavesOnRay, R, T, &Rn, &Tn);
    const glm::vec3 point = kCrownCentre + kSunTravel * (kCrownCentre.y / -kSunTravel.y);  // (1.2, 0, 0)
    const double covered = coveredSkyFraction(glm::dvec3(point), glm::dvec3(kCrownCentre), kCrownRadius);
    render::RenderSettings view = directView(point + glm::vec3(0.1f, 0.4f, 0.05f), point);
    view.terms = render::Terms::Complete;
    view.crownTransmission = false;
    expectNear(centrePixel(forest, view), kGroundColour * sky * glm::vec3(1.0 - covered * (1.0 - Tn)), 2e-3f,
               "forest ground, covered " + std::to_string(covered));
    view.skyOcclusion = false;
    expectNear(centrePixel(forest, view), kGroundColour * sky, 2e-3f, "forest ground, sky_occlusion off");
}
