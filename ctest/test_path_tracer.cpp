// The reference path tracer (ctest/reference/path_tracer.h) against analytic answers (issue 23
// item 5): a closed furnace, a single thin leaf under the sun, a stack of leaf layers against the
// adding solution of one-dimensional diffuse transport, the ground under such a stack, holes that
// let the sun straight through, and the camera's pixel-centre rays against glm's projection.
// CPU only.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <memory>
#include <vector>

#include "path_scene.h"
#include "path_tracer.h"

using namespace canopy::reference;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct SceneBuilder {
    std::vector<Triangle> triangles;
    std::vector<PathSurface> surfaces;

    void triangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const PathSurface& s) {
        Triangle t;
        t.a = a, t.b = b, t.c = c;
        t.index = uint32_t(triangles.size());
        triangles.push_back(t);
        surfaces.push_back(s);
    }
    // A horizontal square of half-size `half` at height y, centred on the y axis.
    void square(double y, double half, const PathSurface& s) {
        const glm::dvec3 a(-half, y, -half), b(-half, y, half), c(half, y, half), d(half, y, -half);
        triangle(a, b, c, s);
        triangle(a, c, d, s);
    }
    // The inside of the cube [-1, 1]^3, every face the surface `s`.
    void closedBox(const PathSurface& s) {
        for (int axis = 0; axis < 3; ++axis)
            for (double side : {-1.0, 1.0}) {
                auto corner = [&](double u, double v) {
                    glm::dvec3 p;
                    p[axis] = side;
                    p[(axis + 1) % 3] = u;
                    p[(axis + 2) % 3] = v;
                    return p;
                };
                triangle(corner(-1, -1), corner(1, -1), corner(1, 1), s);
                triangle(corner(-1, -1), corner(1, 1), corner(-1, 1), s);
            }
    }
    std::unique_ptr<LightCasters> casters(std::function<bool(uint32_t, const Hit&)> holds = nullptr) const {
        return std::make_unique<LightCasters>(triangles, std::vector<double>{}, std::move(holds));
    }
};

struct Estimate {
    glm::dvec3 mean{0.0}, standardError{0.0};
};

// The mean of n samples along one ray and its standard error per channel.
Estimate estimate(const PathTracer& tracer, const glm::dvec3& origin, const glm::dvec3& direction, PathPass pass, uint32_t n,
                  uint64_t seed) {
    PathRandom random(seed);
    glm::dvec3 sum(0.0), squares(0.0);
    for (uint32_t i = 0; i < n; ++i) {
        const glm::dvec3 s = tracer.sample(origin, glm::normalize(direction), pass, random);
        sum += s;
        squares += s * s;
    }
    Estimate e;
    e.mean = sum / double(n);
    e.standardError = glm::sqrt(glm::max(squares / double(n) - e.mean * e.mean, glm::dvec3(0.0)) / double(n));
    return e;
}

// Within 4 standard errors of the analytic value, and the estimate precise enough (1 % of the value)
// for that to mean something.
void expectWithinNoise(const Estimate& e, const glm::dvec3& exact, const char* what) {
    for (int c = 0; c < 3; ++c) {
        EXPECT_LT(e.standardError[c], 0.01 * exact[c]) << what << " channel " << c;
        EXPECT_NEAR(e.mean[c], exact[c], 4.0 * e.standardError[c] + 1e-9)
            << what << " channel " << c << ": " << e.mean[c] << " +- " << e.standardError[c] << " against " << exact[c];
    }
}

void expectExact(const glm::dvec3& got, const glm::dvec3& exact, const char* what) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], exact[c], 1e-9) << what << " channel " << c;
}

PathSurface leaf(const glm::dvec3& r, const glm::dvec3& t) {
    PathSurface s;
    s.reflectance = r;
    s.transmittance = t;
    return s;
}

// Canopy's default leaf and sun: R = the leaf colour, T = 0.3 R, E = pi * the light colour.
const glm::dvec3 kLeafColour(0.25, 0.50, 0.15);
const glm::dvec3 kSunIrradiance = kPi * glm::dvec3(1.0, 0.96, 0.9);

TEST(PathTracer, FurnaceReturnsTheEmissionOverOneMinusTheAlbedo) {
    // A closed box whose walls reflect a and emit Le: every path stays inside, L = Le / (1 - a).
    SceneBuilder b;
    PathSurface wall;
    wall.reflectance = glm::dvec3(0.7);
    wall.emission = glm::dvec3(1.0, 0.5, 0.25);
    b.closedBox(wall);
    const auto casters = b.casters();
    PathSettings settings;
    settings.maxDepth = 100000;  // no cut: the whole series
    const PathTracer tracer(*casters, b.surfaces, PathLights{}, settings);
    expectWithinNoise(estimate(tracer, glm::dvec3(0.1, -0.2, 0.3), glm::dvec3(0.3, 0.5, -0.8), PathPass::Sky, 40000, 7),
                      wall.emission / (1.0 - 0.7), "furnace");
}

TEST(PathTracer, FurnaceCutAtDepthNIsTheGeometricPartialSum) {
    // Without roulette every path of a closed box carries exactly a^k after k events: the cut at N
    // events gives Le (1 + a + ... + a^N), with no noise at all.
    SceneBuilder b;
    PathSurface wall;
    wall.reflectance = glm::dvec3(0.6, 0.7, 0.8);
    wall.emission = glm::dvec3(1.0);
    b.closedBox(wall);
    const auto casters = b.casters();
    for (uint32_t depth : {0u, 1u, 3u, 12u}) {
        PathSettings settings;
        settings.maxDepth = depth;
        settings.rouletteFrom = depth + 1;
        const PathTracer tracer(*casters, b.surfaces, PathLights{}, settings);
        const glm::dvec3 a = wall.reflectance;
        const glm::dvec3 exact = (1.0 - glm::pow(a, glm::dvec3(double(depth + 1)))) / (1.0 - a);
        PathRandom random(3);
        expectExact(tracer.sample(glm::dvec3(0.0), glm::normalize(glm::dvec3(1, 2, 3)), PathPass::Sky, random), exact, "partial sum");
    }
}

TEST(PathTracer, SingleLeafReflectsAndTransmitsExactly) {
    // One leaf alone: what the sun's NEE gives at the first event is all (every later ray escapes).
    // Under the sky either side sees pi L_sky on itself (R back) and on the other side (T through).
    SceneBuilder b;
    const PathSurface thin = leaf(kLeafColour, 0.3 * kLeafColour);
    b.square(0.0, 1.0, thin);
    const auto casters = b.casters();
    PathLights lights;
    lights.sunDirection = glm::normalize(glm::dvec3(-0.45, -1.0, -0.35));
    lights.sunIrradiance = kSunIrradiance;
    lights.skyRadiance = glm::dvec3(0.22, 0.25, 0.30);
    const PathTracer tracer(*casters, b.surfaces, lights, PathSettings{});
    const double cosine = -lights.sunDirection.y;
    const glm::dvec3 target(0.1, 0.0, -0.2), above(0.5, 2.0, 0.7), below(-0.3, -1.5, 0.4);
    PathRandom random(1);
    const glm::dvec3 lit = tracer.sample(above, glm::normalize(target - above), PathPass::Sun, random);
    const glm::dvec3 behind = tracer.sample(below, glm::normalize(target - below), PathPass::Sun, random);
    expectExact(lit, thin.reflectance * kSunIrradiance * cosine / kPi, "lit side");
    expectExact(behind, thin.transmittance * kSunIrradiance * cosine / kPi, "side away from the sun");
    // Canopy's units: the lit side is R * colour * cos.
    EXPECT_NEAR(lit.y, 0.5 * 0.96 * cosine, 1e-12);
    // T = 0.3 R: the lobe weights R / p and T / (1 - p) are both R + T, so the sky has no noise.
    for (const glm::dvec3& eye : {above, below}) {
        const Estimate e = estimate(tracer, eye, target - eye, PathPass::Sky, 2000, 5);
        expectExact(e.mean, (thin.reflectance + thin.transmittance) * lights.skyRadiance, eye.y > 0 ? "sky, top" : "sky, bottom");
    }
}

// n identical symmetric diffuse layers (reflectance r, transmittance t of any incident flux) as one
// layer: the adding equations of one-dimensional transport, exact for infinite planes.
void addLayers(double r, double t, uint32_t n, double* rn, double* tn) {
    *rn = 0.0, *tn = 1.0;  // no layer at all
    for (uint32_t i = 0; i < n; ++i) {
        const double bounce = 1.0 / (1.0 - *rn * r);
        *rn = *rn + *tn * *tn * r * bounce;
        *tn = *tn * t * bounce;
    }
}

glm::dvec3 perChannel(const glm::dvec3& r, const glm::dvec3& t, uint32_t n, bool reflected) {
    glm::dvec3 out;
    for (int c = 0; c < 3; ++c) {
        double rn = 0, tn = 0;
        addLayers(r[c], t[c], n, &rn, &tn);
        out[c] = reflected ? rn : tn;
    }
    return out;
}

// A stack of n leaf layers 0.2 apart, the top at y = 1 + 0.2 (n - 1), wide enough to be infinite.
constexpr double kWide = 1e5, kSpacing = 0.2;
// Enough samples for a standard error under 1 % of every channel (the sky under 3 layers needs most).
constexpr uint32_t kSlabSamples = 200000;
void stack(SceneBuilder& b, uint32_t n, const PathSurface& layer) {
    for (uint32_t i = 0; i < n; ++i) b.square(1.0 + kSpacing * double(i), kWide, layer);
}

// A bright leaf, so that most of the light scatters many times.
const PathSurface kBrightLeaf = leaf(glm::dvec3(0.45, 0.50, 0.30), glm::dvec3(0.40, 0.45, 0.20));

PathSettings unlimited() {
    PathSettings s;
    s.maxDepth = 100000;
    return s;
}

TEST(PathTracer, StackOfLeavesMatchesTheAddingSolution) {
    for (uint32_t n : {1u, 2u, 5u}) {
        SceneBuilder b;
        stack(b, n, kBrightLeaf);
        const auto casters = b.casters();
        PathLights lights;
        lights.sunDirection = glm::normalize(glm::dvec3(0.5, -1.0, 0.3));
        lights.sunIrradiance = kSunIrradiance;
        const PathTracer tracer(*casters, b.surfaces, lights, unlimited());
        const glm::dvec3 onTop = kSunIrradiance * -lights.sunDirection.y;  // the flux on the top layer
        const double top = 1.0 + kSpacing * double(n - 1);
        // Every layer sends out diffuse light: radiance = flux / pi, whatever the viewing direction.
        const Estimate up = estimate(tracer, glm::dvec3(0.0, top + 1.0, 0.0), glm::dvec3(0.2, -1.0, 0.1), PathPass::Sun, kSlabSamples, 11 + n);
        const Estimate down = estimate(tracer, glm::dvec3(0.0, 0.0, 0.0), glm::dvec3(-0.1, 1.0, 0.3), PathPass::Sun, kSlabSamples, 17 + n);
        SCOPED_TRACE("layers " + std::to_string(n));
        expectWithinNoise(up, onTop * perChannel(kBrightLeaf.reflectance, kBrightLeaf.transmittance, n, true) / kPi, "upward flux above");
        expectWithinNoise(down, onTop * perChannel(kBrightLeaf.reflectance, kBrightLeaf.transmittance, n, false) / kPi,
                          "downward flux under");
    }
}

TEST(PathTracer, GroundUnderLeavesGetsWhatTheStackPassesDown) {
    // Ground albedo g under the stack: irradiance T_n E / (1 - R_n g) (light bounced between the
    // two included), seen as radiance g E_ground / pi; the sun at an angle, and the sky.
    const glm::dvec3 ground(0.35, 0.33, 0.28);
    for (uint32_t n : {1u, 3u}) {
        SceneBuilder b;
        stack(b, n, kBrightLeaf);
        PathSurface soil;
        soil.reflectance = ground;
        b.square(0.0, kWide, soil);
        const auto casters = b.casters();
        PathLights lights;
        lights.sunDirection = glm::normalize(glm::dvec3(-0.45, -1.0, -0.35));
        lights.sunIrradiance = kSunIrradiance;
        lights.skyRadiance = glm::dvec3(0.22, 0.25, 0.30);
        const PathTracer tracer(*casters, b.surfaces, lights, unlimited());
        const glm::dvec3 rn = perChannel(kBrightLeaf.reflectance, kBrightLeaf.transmittance, n, true);
        const glm::dvec3 tn = perChannel(kBrightLeaf.reflectance, kBrightLeaf.transmittance, n, false);
        const glm::dvec3 passedDown = tn / (1.0 - rn * ground);
        const glm::dvec3 eye(0.0, 0.5, 0.0), look(0.3, -1.0, 0.2);
        SCOPED_TRACE("layers " + std::to_string(n));
        expectWithinNoise(estimate(tracer, eye, look, PathPass::Sun, kSlabSamples, 23 + n),
                          ground * kSunIrradiance * -lights.sunDirection.y * passedDown / kPi, "ground, sun");
        expectWithinNoise(estimate(tracer, eye, look, PathPass::Sky, kSlabSamples, 29 + n), ground * lights.skyRadiance * passedDown,
                          "ground, sky");
    }
}

TEST(PathTracer, HolesLetTheSunStraightThrough) {
    // A black leaf (nothing reflected or transmitted) over a ground, holes where x < 0: the ground
    // under a hole gets the whole sun, the ground under the leaf none.
    SceneBuilder b;
    b.square(1.0, 2.0, leaf(glm::dvec3(0.0), glm::dvec3(0.0)));
    PathSurface soil;
    soil.reflectance = glm::dvec3(0.35, 0.33, 0.28);
    b.square(0.0, 50.0, soil);
    // The leaf is triangles 0 and 1; holds() sees the hit, so it finds x from the barycentrics.
    const std::vector<Triangle> tris = b.triangles;
    const auto casters = b.casters([tris](uint32_t index, const Hit& hit) {
        if (index > 1) return true;
        const Triangle& t = tris[index];
        const double x = (1.0 - hit.u - hit.v) * t.a.x + hit.u * t.b.x + hit.v * t.c.x;
        return x >= 0.0;
    });
    PathLights lights;
    lights.sunIrradiance = kSunIrradiance;  // straight down
    const PathTracer tracer(*casters, b.surfaces, lights, PathSettings{});
    PathRandom random(9);
    const glm::dvec3 underHole = tracer.sample(glm::dvec3(-1.0, 3.0, 0.0), glm::dvec3(0.0, -1.0, 0.0), PathPass::Sun, random);
    const glm::dvec3 underLeaf = tracer.sample(glm::dvec3(1.0, 0.5, 0.0), glm::dvec3(0.0, -1.0, 0.0), PathPass::Sun, random);
    expectExact(underHole, soil.reflectance * kSunIrradiance / kPi, "ground seen through a hole");
    expectExact(underLeaf, glm::dvec3(0.0), "ground in the leaf's shadow");
}

TEST(PathTracer, CameraRaysPassThroughPixelCentresAsTheRasteriserSamples) {
    // glm's look-at + perspective (OpenGL clip, y up) must put the ray through pixel (x, y) at that
    // pixel's centre, row 0 at the top.
    PathCamera camera;
    camera.position = glm::dvec3(4.0, 3.0, 5.0);
    camera.target = glm::dvec3(0.0, 2.0, 0.0);
    camera.fovYDegrees = 40.0;
    camera.width = 24, camera.height = 18;
    const glm::dmat4 viewProj = glm::perspective(glm::radians(40.0), 24.0 / 18.0, 0.1, 100.0) *
                                glm::lookAt(camera.position, camera.target, camera.up);
    for (uint32_t y : {0u, 7u, 17u})
        for (uint32_t x : {0u, 11u, 23u}) {
            const glm::dvec4 clip = viewProj * glm::dvec4(camera.position + 10.0 * camera.rayThrough(x, y), 1.0);
            EXPECT_NEAR(clip.x / clip.w, 2.0 * (x + 0.5) / 24.0 - 1.0, 1e-9) << x << "," << y;
            EXPECT_NEAR(clip.y / clip.w, 1.0 - 2.0 * (y + 0.5) / 18.0, 1e-9) << x << "," << y;
        }
}

TEST(PathTracer, ImagesAreTheSameWhateverTheThreadCount) {
    SceneBuilder b;
    b.square(0.0, 1.0, leaf(kLeafColour, glm::dvec3(0.1, 0.3, 0.05)));
    PathSurface soil;
    soil.reflectance = glm::dvec3(0.35);
    b.square(-1.0, 5.0, soil);
    const auto casters = b.casters();
    PathLights lights;
    lights.sunIrradiance = kSunIrradiance;
    lights.skyRadiance = glm::dvec3(0.2);
    const PathTracer tracer(*casters, b.surfaces, lights, PathSettings{});
    PathCamera camera;
    camera.position = glm::dvec3(2.0, 2.0, 3.0);
    camera.target = glm::dvec3(0.0);
    camera.width = 12, camera.height = 9;
    for (PathPass pass : {PathPass::Sun, PathPass::Sky}) {
        const auto one = renderPass(tracer, camera, pass, 16, 42, 1);
        const auto three = renderPass(tracer, camera, pass, 16, 42, 3);
        const auto other = renderPass(tracer, camera, pass, 16, 43, 3);
        EXPECT_EQ(one, three);
        EXPECT_NE(one, other);  // the seed matters
    }
}

// ---- the scene model as the path tracer sees it (ctest/path_scene.h): textures and COLOR_0 ----

// One square leaf (two triangles, leaf 1) at y = 0 facing +Y, half-size 1, uvs (0,0)..(1,1) over x, z
// in [-1, 1], with material 0; COLOR_0 per corner when `colours` has 4.
canopy::scene::Scene texturedLeafScene(const canopy::scene::Material& material, const std::vector<glm::vec4>& colours) {
    canopy::scene::Scene s;
    canopy::scene::Primitive p;
    p.name = "leaf";
    p.surface = canopy::scene::SurfaceClass::Foliage;
    p.material = 0;
    p.positions = {{-1.f, 0.f, -1.f}, {-1.f, 0.f, 1.f}, {1.f, 0.f, 1.f}, {1.f, 0.f, -1.f}};
    p.normals.assign(4, glm::vec3(0.f, 1.f, 0.f));
    p.texcoords = {{0.f, 0.f}, {0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}};
    p.colors = colours;
    p.indices = {0, 1, 2, 0, 2, 3};
    p.leafIds.assign(4, 1u);
    s.primitives.push_back(p);
    s.materials.push_back(material);
    canopy::scene::Leaf leaf;
    leaf.triangleCount = 2;
    leaf.transparency = material.transparency;
    s.leaves.push_back(leaf);
    return s;
}

canopy::scene::Texture solidTexture(uint8_t r, uint8_t g, uint8_t b) {
    canopy::scene::Texture t;
    t.width = t.height = 2;
    t.rgba.resize(16);
    for (size_t i = 0; i < t.rgba.size(); i += 4) {
        t.rgba[i] = r;
        t.rgba[i + 1] = g;
        t.rgba[i + 2] = b;
        t.rgba[i + 3] = 255;
    }
    return t;
}

TEST(PathScene, SrgbTexelsDecodeAndFilterBilinearlyWithRepeat) {
    // The IEC 61966-2-1 curve at its ends and at a value on each branch.
    EXPECT_EQ(canopy::test::srgbToLinear(0), 0.0);
    EXPECT_NEAR(canopy::test::srgbToLinear(255), 1.0, 1e-15);
    EXPECT_NEAR(canopy::test::srgbToLinear(10), 10.0 / 255.0 / 12.92, 1e-15);
    EXPECT_NEAR(canopy::test::srgbToLinear(188), std::pow((188.0 / 255.0 + 0.055) / 1.055, 2.4), 1e-15);
    EXPECT_NEAR(canopy::test::srgbToLinear(188), 0.5029, 1e-4);  // sRGB 188 is about half the light
    // A 2x1 texture, black and white: at texel centres the texel, halfway between them the mean of
    // the LINEAR values, and across the seam (u = 0 and u = 1) the mean too (repeat).
    canopy::scene::Texture t;
    t.width = 2, t.height = 1;
    t.rgba = {0, 0, 0, 255, 255, 188, 10, 255};
    const glm::dvec3 white(1.0, canopy::test::srgbToLinear(188), canopy::test::srgbToLinear(10));
    expectExact(canopy::test::bilinearLinearRgb(t, {0.25, 0.5}), glm::dvec3(0.0), "texel 0's centre");
    expectExact(canopy::test::bilinearLinearRgb(t, {0.75, 0.5}), white, "texel 1's centre");
    expectExact(canopy::test::bilinearLinearRgb(t, {0.5, 0.5}), 0.5 * white, "between the texels");
    expectExact(canopy::test::bilinearLinearRgb(t, {0.0, 0.5}), 0.5 * white, "the seam, u = 0");
    expectExact(canopy::test::bilinearLinearRgb(t, {1.0, 0.9}), 0.5 * white, "the seam, u = 1");
    expectExact(canopy::test::bilinearLinearRgb(t, {-1.75, 7.5}), glm::dvec3(0.0), "texel 0 a few repeats away");
}

TEST(PathScene, TexturedLeafReflectsAndTransmitsFactorTimesTexelTimesVertexColour) {
    // A textured, vertex-coloured leaf under the sun, seen from above (lit) and below: R = C and
    // T = t C with C = factor x linear(texel) x COLOR_0, exactly (every later ray escapes).
    canopy::scene::Material material;
    material.baseColor = glm::vec4(0.8f, 0.6f, 0.5f, 1.f);
    material.baseColorTexture = 0;
    material.transparency = 0.3f;
    const std::vector<glm::vec4> colours(4, glm::vec4(0.5f, 1.f, 0.25f, 1.f));
    canopy::scene::Scene s = texturedLeafScene(material, colours);
    s.textures.push_back(solidTexture(200, 100, 50));
    const canopy::test::PathScene scene = canopy::test::pathSceneOf(s);
    EXPECT_EQ(scene.texturedTriangles, 2u);
    EXPECT_EQ(scene.colouredTriangles, 2u);
    PathLights lights;
    lights.sunDirection = glm::normalize(glm::dvec3(0.3, -1.0, 0.2));
    lights.sunIrradiance = kSunIrradiance;
    const PathTracer tracer(*scene.geometry, scene.surfaces, lights, PathSettings{}, scene.tint);
    using canopy::test::srgbToLinear;
    const glm::dvec3 texel(srgbToLinear(200), srgbToLinear(100), srgbToLinear(50));
    // The factor as the material stores it (float).
    const glm::dvec3 c = glm::dvec3(glm::vec3(material.baseColor)) * texel * glm::dvec3(0.5, 1.0, 0.25);
    const double cosine = -lights.sunDirection.y;
    const glm::dvec3 target(0.2, 0.0, -0.4);
    PathRandom random(3);
    expectExact(tracer.sample(target + glm::dvec3(0.1, 2.0, 0.3), glm::normalize(glm::dvec3(-0.1, -2.0, -0.3)), PathPass::Sun, random),
                c * kSunIrradiance * cosine / kPi, "lit side");
    expectExact(tracer.sample(target - glm::dvec3(0.2, 1.5, 0.1), glm::normalize(glm::dvec3(0.2, 1.5, 0.1)), PathPass::Sun, random),
                double(material.transparency) * c * kSunIrradiance * cosine / kPi, "side away from the sun");
}

TEST(PathScene, VertexColoursAreInterpolatedOverTheTriangle) {
    // COLOR_0 red at (x, z) = (-1, -1), green at (1, 1), blue at the other two corners: C = factor x
    // the barycentric blend of the corners' colours, in each of the two triangles. No texture.
    canopy::scene::Material material;
    material.baseColor = glm::vec4(0.6f, 0.8f, 0.4f, 1.f);
    const std::vector<glm::vec4> colours = {{1.f, 0.f, 0.f, 1.f}, {0.f, 0.f, 1.f, 1.f}, {0.f, 1.f, 0.f, 1.f}, {0.f, 0.f, 1.f, 1.f}};
    const canopy::test::PathScene scene = canopy::test::pathSceneOf(texturedLeafScene(material, colours));
    EXPECT_EQ(scene.texturedTriangles, 0u);
    PathLights lights;
    lights.sunIrradiance = kSunIrradiance;  // straight down
    const PathTracer tracer(*scene.geometry, scene.surfaces, lights, PathSettings{}, scene.tint);
    PathRandom random(5);
    const glm::dvec3 down(0.0, -1.0, 0.0), factor(glm::vec3(material.baseColor));  // the factor as stored (float)
    expectExact(tracer.sample(glm::dvec3(0.0, 1.0, 0.5), down, PathPass::Sun, random),
                factor * glm::dvec3(0.25, 0.5, 0.25) * kSunIrradiance / kPi, "(0, 0.5): 1/4 red, 1/2 green, 1/4 blue");
    expectExact(tracer.sample(glm::dvec3(0.5, 1.0, -0.5), down, PathPass::Sun, random),
                factor * glm::dvec3(0.25, 0.25, 0.5) * kSunIrradiance / kPi, "a quarter of the way to (1, -1)");
}

TEST(PathScene, BakedDisplayColourIsNoAlbedo) {
    // A COLOR_0 Canopy's bake wrote (its display copy of the front ambient, Primitive::colorsFromBake)
    // tints nothing: the lit side reflects the factor alone. No texture.
    canopy::scene::Material material;
    material.baseColor = glm::vec4(0.6f, 0.8f, 0.4f, 1.f);
    canopy::scene::Scene s = texturedLeafScene(material, std::vector<glm::vec4>(4, glm::vec4(0.1f, 0.2f, 0.05f, 1.f)));
    s.primitives[0].colorsFromBake = true;
    const canopy::test::PathScene scene = canopy::test::pathSceneOf(s);
    EXPECT_EQ(scene.colouredTriangles, 0u);
    PathLights lights;
    lights.sunIrradiance = kSunIrradiance;  // straight down
    const PathTracer tracer(*scene.geometry, scene.surfaces, lights, PathSettings{}, scene.tint);
    PathRandom random(7);
    expectExact(tracer.sample(glm::dvec3(0.0, 1.0, 0.5), glm::dvec3(0.0, -1.0, 0.0), PathPass::Sun, random),
                glm::dvec3(glm::vec3(material.baseColor)) * kSunIrradiance / kPi, "the factor alone");
}

}  // namespace

namespace {

// texturedLeafScene's leaf (the plane y = 0, 2 m square, no texture, white COLOR_0) with every corner's
// NORMAL turned from +y by `degrees` about the x axis, toward +z.
canopy::scene::Scene bentNormalLeafScene(const canopy::scene::Material& material, double degrees) {
    canopy::scene::Scene s = texturedLeafScene(material, std::vector<glm::vec4>(4, glm::vec4(1.f)));
    const double a = degrees * kPi / 180.0;
    s.primitives[0].normals.assign(4, glm::vec3(0.f, float(std::cos(a)), float(std::sin(a))));
    return s;
}

TEST(PathScene, ShadingNormalTurnsTheLobesCosine) {
    // The sun straight down on a leaf whose NORMAL is bent 40 degrees off its plane's: with the shading
    // normals the lit side reflects C E cos 40 / pi and the far side transmits t C E cos 40 / pi; about
    // the plane (the default) C E / pi and t C E / pi. Every later ray escapes: each sample is exact.
    canopy::scene::Material material;
    material.baseColor = glm::vec4(0.6f, 0.8f, 0.4f, 1.f);
    material.transparency = 0.3f;
    const canopy::scene::Scene s = bentNormalLeafScene(material, 40.0);
    const canopy::test::PathScene plane = canopy::test::pathSceneOf(s);
    const canopy::test::PathScene bent = canopy::test::pathSceneOf(s, true);
    EXPECT_FALSE(plane.shadingNormal);
    ASSERT_TRUE(bent.shadingNormal);
    PathLights lights;
    lights.sunIrradiance = kSunIrradiance;  // straight down
    const glm::dvec3 c(glm::vec3(material.baseColor));
    // The cosine of the normal as stored (float), normalised.
    const double t = double(material.transparency), cosine = glm::normalize(glm::dvec3(s.primitives[0].normals[0])).y;
    EXPECT_NEAR(cosine, std::cos(40.0 * kPi / 180.0), 1e-7);
    const glm::dvec3 above(0.1, 1.0, 0.2), below(0.1, -1.0, 0.2), down(0.0, -1.0, 0.0);
    PathRandom random(11);
    const PathTracer about(*plane.geometry, plane.surfaces, lights, PathSettings{}, plane.tint, plane.shadingNormal);
    expectExact(about.sample(above, down, PathPass::Sun, random), c * kSunIrradiance / kPi, "plane: lit side");
    expectExact(about.sample(below, -down, PathPass::Sun, random), t * c * kSunIrradiance / kPi, "plane: far side");
    const PathTracer turned(*bent.geometry, bent.surfaces, lights, PathSettings{}, bent.tint, bent.shadingNormal);
    expectExact(turned.sample(above, down, PathPass::Sun, random), c * kSunIrradiance * cosine / kPi, "shading normal: lit side");
    expectExact(turned.sample(below, -down, PathPass::Sun, random), t * c * kSunIrradiance * cosine / kPi, "shading normal: far side");
}

TEST(PathScene, BentNormalNeverReflectsASunBehindThePlane) {
    // The NORMAL bent 60 degrees toward +z and the sun low behind the leaf's plane (below it, from +z):
    // the shading normal faces the sun (cos > 0) but the plane puts it on the other side, so the lit
    // side seen from above gets no reflected sun (and no transmitted one either: the lobe is chosen by
    // the shading normal). Opaque, the same: no sun through the plane.
    for (const double transparency : {0.3, 0.0}) {
        canopy::scene::Material material;
        material.baseColor = glm::vec4(0.6f, 0.8f, 0.4f, 1.f);
        material.transparency = float(transparency);
        const canopy::test::PathScene bent = canopy::test::pathSceneOf(bentNormalLeafScene(material, 60.0), true);
        PathLights lights;
        lights.sunDirection = glm::normalize(glm::dvec3(0.0, 0.3, -1.0));  // travelling up and toward -z
        lights.sunIrradiance = kSunIrradiance;
        const PathTracer turned(*bent.geometry, bent.surfaces, lights, PathSettings{}, bent.tint, bent.shadingNormal);
        PathRandom random(13);
        for (int k = 0; k < 64; ++k)
            expectExact(turned.sample(glm::dvec3(0.1, 1.0, 0.2), glm::dvec3(0.0, -1.0, 0.0), PathPass::Sun, random), glm::dvec3(0.0),
                        transparency > 0.0 ? "leaf: sun behind the plane" : "opaque: sun behind the plane");
    }
}

}  // namespace
