// The bake's neighbour lists and the leaf-to-leaf light over them (canopy/leaf_neighbours.h; docs/bake.md,
// "Which leaves a leaf sees") against answers derived here, not from the implementation:
//   * a leaf alone sees only sky;
//   * two directly opposed parallel squares: the part of one's cosine-weighted view the other fills is
//     their view factor, the closed form of the radiative-transfer tables (Howell's C-11), and the side
//     each sees is the other's facing side; a mask's holes and an occluder between them change it as
//     they must; a ground below blocks the sky by the same factor and is kept with its albedo;
//   * a uniform slab of n wide layers under the sky from both sides: the light every inner side
//     gathers, against the exact one-dimensional transport solved here layer by layer, for lists
//     written by hand (exact) and for lists the rays found (within the layers' edge losses);
//   * the sun scattered between two wide layers (neighbourSun): the adding solution with their view factor;
//   * the sun on the ground or wood a leaf sees (neighbourSun): a leaf over a surface of its own size
//     and shape, the sun overhead (the leaf's shadow covers all it sees: nothing), through holes of
//     half its area (half), from 60 degrees (the shadow falls beside it: the whole times cos 60);
//   * the bake with lists on: two facing layers get the sky their rays find and the adding solution
//     between them with their view factor.
// CPU only.
#include <canopy/leaf_neighbours.h>
#include <canopy/scene_bake.h>

#include <gtest/gtest.h>

#include "slab_transport.h"

#include <cmath>
#include <vector>

namespace {

using namespace canopy;
using scene::LeafNeighbourLists;

constexpr double kPi = 3.14159265358979323846;

// A horizontal square of side `size` centred on (0, y, 0), one leaf (or an occluder), its front up.
void addSquare(scene::Primitive* p, float y, float size, uint32_t leafId) {
    const uint32_t base = uint32_t(p->positions.size());
    const float h = 0.5f * size;
    for (glm::vec3 c : {glm::vec3(-h, y, h), glm::vec3(-h, y, -h), glm::vec3(h, y, -h), glm::vec3(h, y, h)}) {
        p->positions.push_back(c);
        p->normals.push_back({0, 1, 0});
        if (leafId) p->leafIds.push_back(leafId);
    }
    // Counter-clockwise seen from +y: the front faces up.
    for (uint32_t i : {0u, 3u, 2u, 0u, 2u, 1u}) p->indices.push_back(base + i);
}

// Horizontal layers of squares, leaf 1 the highest; an optional occluder square at `occluderY`.
scene::Scene layers(const std::vector<float>& heights, float size, float occluderY = NAN) {
    scene::Scene s;
    s.source = "test(layers)";
    s.materials.push_back(scene::Material{});
    scene::Primitive p;
    p.name = "leaves";
    p.surface = scene::SurfaceClass::Foliage;
    p.material = 0;
    for (size_t k = 0; k < heights.size(); ++k) {
        addSquare(&p, heights[k], size, uint32_t(k + 1));
        s.leaves.push_back({0, uint32_t(2 * k), 2, 0.3f});
    }
    s.primitives.push_back(p);
    if (!std::isnan(occluderY)) {
        scene::Primitive o;
        o.name = "trunk";
        o.surface = scene::SurfaceClass::Occluder;
        addSquare(&o, occluderY, size, 0);
        s.primitives.push_back(o);
    }
    return s;
}

// Two directly opposed parallel rectangles a x b at distance c (Howell, A Catalog of Radiation Heat
// Transfer Configuration Factors, C-11).
double parallelRectanglesViewFactor(double a, double b, double c) {
    const double x = a / c, y = b / c;
    const double x1 = std::sqrt(1 + x * x), y1 = std::sqrt(1 + y * y);
    return 2.0 / (kPi * x * y) *
           (std::log(std::sqrt((1 + x * x) * (1 + y * y) / (1 + x * x + y * y))) + x * y1 * std::atan(x / y1) +
            y * x1 * std::atan(y / x1) - x * std::atan(x) - y * std::atan(y));
}

double weightOf(const LeafNeighbourLists& lists, uint32_t side, uint32_t neighbour) {
    double w = 0.0;
    for (uint32_t k = lists.first[side]; k < lists.first[side + 1]; ++k)
        if (lists.entries[k].side == neighbour) w += lists.entries[k].weight;
    return w;
}

scene::LeafNeighbourSettings manyRays() {
    scene::LeafNeighbourSettings s;
    s.raysPerSide = 8192;
    return s;
}

TEST(LeafNeighbours, ALeafAloneSeesOnlySky) {
    const scene::Scene s = layers({1.f}, 1.f);
    const std::vector<double> coverage = {1.0};
    const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, manyRays());
    ASSERT_EQ(lists.sideCount(), 2u);
    for (uint32_t side : {0u, 1u}) {
        EXPECT_FLOAT_EQ(lists.sky[side], 1.f);
        EXPECT_FLOAT_EQ(lists.leafShare[side], 0.f);
        EXPECT_EQ(lists.first[side + 1], lists.first[side]);
    }
}

TEST(LeafNeighbours, TwoFacingSquaresSeeEachOtherByTheirViewFactor) {
    for (double distance : {0.5, 1.0, 2.0}) {
        const scene::Scene s = layers({float(distance), 0.f}, 1.f);
        const std::vector<double> coverage = {1.0, 1.0};
        const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, manyRays());
        const double f = parallelRectanglesViewFactor(1.0, 1.0, distance);
        // Leaf 1's back (side 1) looks down at leaf 2's front (side 2), and leaf 2's front up at leaf 1's back.
        EXPECT_NEAR(weightOf(lists, 1, 2), f, 0.01) << "distance " << distance;
        EXPECT_NEAR(weightOf(lists, 2, 1), f, 0.01) << "distance " << distance;
        EXPECT_NEAR(lists.sky[1], 1.0 - f, 0.01);
        EXPECT_NEAR(lists.leafShare[1], f, 0.01);
        // The outer sides see nothing but sky.
        EXPECT_FLOAT_EQ(lists.sky[0], 1.f);
        EXPECT_FLOAT_EQ(lists.sky[3], 1.f);
        EXPECT_EQ(lists.first[1], lists.first[0]);
    }
}

TEST(LeafNeighbours, HolesLetRaysThroughAndOccludersStopThem) {
    const double f = parallelRectanglesViewFactor(1.0, 1.0, 1.0);
    {
        // Leaf 2 keeps half its area (its mask's coverage): half the rays that reach it pass on to the sky.
        const scene::Scene s = layers({1.f, 0.f}, 1.f);
        const std::vector<double> coverage = {1.0, 0.5};
        const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, manyRays());
        EXPECT_NEAR(weightOf(lists, 1, 2), 0.5 * f, 0.015);
        EXPECT_NEAR(lists.sky[1], 1.0 - 0.5 * f, 0.015);
    }
    {
        // An occluder between them: leaf 1's back sees the occluder (blocked, no neighbour), not leaf 2.
        const scene::Scene s = layers({1.f, 0.f}, 1.f, 0.5f);
        const std::vector<double> coverage = {1.0, 1.0};
        const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, manyRays());
        EXPECT_NEAR(weightOf(lists, 1, 2), 0.0, 1e-9);
        EXPECT_NEAR(lists.leafShare[1], 0.0, 1e-9);
        EXPECT_NEAR(lists.sky[1], 1.0 - parallelRectanglesViewFactor(1.0, 1.0, 0.5), 0.01);
    }
}

TEST(LeafNeighbours, TheGroundBlocksTheSkyAndSendsItsAlbedo) {
    // A leaf 1 above a ground square of albedo 0.2 (a receiver): the leaf's back sees the ground by the
    // squares' view factor, kept as that part times the ground's albedo, not as sky and not as a neighbour.
    scene::Scene s = layers({1.f}, 1.f);
    scene::Material ground;
    ground.baseColor = glm::vec4(0.2f, 0.2f, 0.2f, 1.f);
    s.materials.push_back(ground);
    scene::Primitive g;
    g.name = "ground";
    g.surface = scene::SurfaceClass::Receiver;
    g.material = 1;
    addSquare(&g, 0.f, 1.f, 0);
    s.primitives.push_back(g);
    const std::vector<double> coverage = {1.0};
    const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, manyRays());
    const double f = parallelRectanglesViewFactor(1.0, 1.0, 1.0);
    EXPECT_NEAR(lists.sky[1], 1.0 - f, 0.01);
    EXPECT_NEAR(lists.surfaceAlbedo[1].x, 0.2 * f, 0.002);
    EXPECT_FLOAT_EQ(lists.leafShare[1], 0.f);
    EXPECT_FLOAT_EQ(lists.sky[0], 1.f);
    // The gather gives that part the albedo times the radiance a white surface there sends.
    std::vector<BounceLeaf> leaves(1);
    leaves[0].front = {glm::dvec3(1.0), lists.sky[0], glm::dvec3(0.5), glm::dvec3(0.15)};
    leaves[0].back = {glm::dvec3(lists.sky[1]), lists.sky[1], glm::dvec3(0.5), glm::dvec3(0.15)};
    leaves[0].area = 1.0;
    const std::vector<glm::dvec3> gathered = scene::gatherNeighbourLight(lists, leaves, glm::dvec3(0.0), glm::dvec3(2.0));
    EXPECT_NEAR(gathered[1].x, 2.0 * lists.surfaceAlbedo[1].x, 1e-6);
    EXPECT_NEAR(gathered[0].x, 0.0, 1e-12);
}

// The slab's sides for the gather: the outer ones open to the sky, the inner ones blocked whole.
std::vector<BounceLeaf> slabLeaves(int n, double r, double t, double sky) {
    std::vector<BounceLeaf> leaves(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
        const bool top = k == 0, bottom = k == n - 1;
        leaves[size_t(k)].front = {glm::dvec3(top ? sky : 0.0), top ? 1.0 : 0.0, glm::dvec3(r), glm::dvec3(t)};
        leaves[size_t(k)].back = {glm::dvec3(bottom ? sky : 0.0), bottom ? 1.0 : 0.0, glm::dvec3(r), glm::dvec3(t)};
        leaves[size_t(k)].area = 1.0;
    }
    return leaves;
}

TEST(LeafNeighbours, AnInfiniteSlabsListsGiveTheTransportSolution) {
    const double r = 0.5, t = 0.15, sky = 1.0;   // the default tree's green: R = C, T = 0.3 C
    for (int n : {2, 3, 5, 8}) {
        // Each inner side sees only the facing side of the next layer, whole.
        LeafNeighbourLists lists;
        for (int k = 0; k < n; ++k)
            for (int side = 0; side < 2; ++side) {
                lists.first.push_back(uint32_t(lists.entries.size()));
                const bool inner = side == 0 ? k > 0 : k < n - 1;
                lists.sky.push_back(inner ? 0.f : 1.f);
                lists.leafShare.push_back(inner ? 1.f : 0.f);
                if (inner) lists.entries.push_back({uint32_t(side == 0 ? 2 * (k - 1) + 1 : 2 * (k + 1)), 1.f});
            }
        lists.first.push_back(uint32_t(lists.entries.size()));
        const std::vector<BounceLeaf> leaves = slabLeaves(n, r, t, sky);
        scene::NeighbourSweeps sweeps;
        const std::vector<glm::dvec3> gathered = scene::gatherNeighbourLight(lists, leaves, glm::dvec3(0.0), glm::dvec3(0.0), 500, &sweeps);
        const std::vector<double> exact = test::slabSideIrradiance(n, r, t, sky);
        for (int s = 0; s < 2 * n; ++s) {
            const bool outer = s == 0 || s == 2 * n - 1;
            EXPECT_NEAR(gathered[size_t(s)].x, outer ? 0.0 : exact[size_t(s)], 1e-7) << n << " layers, side " << s;
        }
        EXPECT_LT(sweeps.sweeps, 500u);
    }
}

TEST(LeafNeighbours, AWideSlabsRaysGiveTheTransportSolution) {
    // Layers 20 wide, 0.2 apart: their view of each other is 0.98 of their view (the rest the sky at
    // the edges), so the gathered light is within a few per cent of the infinite slab's.
    const double r = 0.5, t = 0.15, sky = 1.0;
    const int n = 5;
    std::vector<float> heights;
    for (int k = 0; k < n; ++k) heights.push_back(0.2f * float(n - 1 - k));
    const scene::Scene s = layers(heights, 20.f);
    const std::vector<double> coverage(size_t(n), 1.0);
    scene::LeafNeighbourSettings settings;
    settings.raysPerSide = 2048;
    const LeafNeighbourLists lists = scene::leafNeighbourLists(s, coverage, settings);
    const std::vector<BounceLeaf> leaves = slabLeaves(n, r, t, sky);
    const std::vector<glm::dvec3> gathered = scene::gatherNeighbourLight(lists, leaves, glm::dvec3(0.0), glm::dvec3(0.0));
    const std::vector<double> exact = test::slabSideIrradiance(n, r, t, sky);
    for (int side = 1; side < 2 * n - 1; ++side)
        EXPECT_NEAR(gathered[size_t(side)].x / exact[size_t(side)], 1.0, 0.04) << "side " << side;
}

TEST(LeafNeighbours, ASideWithoutEntriesGetsTheMeanField) {
    // Blocked by half (the bake's v = 0.5) but no ray met a leaf: the mean field's L fills the blocked part.
    LeafNeighbourLists lists;
    lists.sky = {1.f, 1.f};
    lists.leafShare = {0.f, 0.f};
    lists.first = {0, 0, 0};
    std::vector<BounceLeaf> leaves(1);
    leaves[0].front = {glm::dvec3(1.0), 0.5, glm::dvec3(0.5), glm::dvec3(0.15)};
    leaves[0].back = {glm::dvec3(1.0), 1.0, glm::dvec3(0.5), glm::dvec3(0.15)};
    leaves[0].area = 1.0;
    const std::vector<glm::dvec3> gathered = scene::gatherNeighbourLight(lists, leaves, glm::dvec3(0.2), glm::dvec3(0.0));
    EXPECT_NEAR(gathered[0].x, 0.1, 1e-12);
    EXPECT_NEAR(gathered[1].x, 0.0, 1e-12);
}

TEST(LeafNeighbours, TheBakeGivesEachSideItsRaysSkyAndWhatItsNeighboursSend) {
    // Two wide layers 0.2 apart, seeing each other by their view factor f (0.98; the rest is sky at the
    // edges). With lists each side's sky is its rays' (the ID cube's counts below say the inner sides
    // see none): the inner sides get the sky 1 - f and, from each other, the adding solution with f:
    //   E_in = f (R (I (1 - f) + E_in) + T I)  =>  E_in = f (R (1 - f) + T) I / (1 - f R),
    // and show R (I (1 - f) + E_in) + T I; the outer sides R I + T (I (1 - f) + E_in).
    scene::Scene s = layers({0.2f, 0.f}, 20.f);
    s.materials[0].baseColor = glm::vec4(0.5f, 0.5f, 0.5f, 1.f);
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(s, true);
    BakeFraming framing{};
    framing.texelArea = 4.0;   // 100 texels per unoccluded side, as the counts below
    const std::vector<uint32_t> counts = {100, 0, 0, 100};
    scene::SceneBakeSettings settings;
    settings.ambientColor = glm::dvec3(1.0);
    settings.leafBounce = true;
    settings.leafNeighbourRays = 8192;
    scene::SceneBakeResult withLists, meanField;
    std::string error;
    ASSERT_EQ(scene::ambientFromCounts(s, geometry, counts, framing, settings, &withLists, &error), Result::Success) << error;
    settings.leafNeighbourRays = 0;
    ASSERT_EQ(scene::ambientFromCounts(s, geometry, counts, framing, settings, &meanField, &error), Result::Success) << error;
    const double f = parallelRectanglesViewFactor(20.0, 20.0, 0.2), r = 0.5, t = 0.3 * 0.5;
    const double inner = f * (r * (1.0 - f) + t) / (1.0 - f * r);
    ASSERT_EQ(withLists.terms.size(), 2u);
    EXPECT_NEAR(withLists.terms[0].back.x, r * ((1.0 - f) + inner) + t, 0.003);
    EXPECT_NEAR(withLists.terms[1].front.x, r * ((1.0 - f) + inner) + t, 0.003);
    EXPECT_NEAR(withLists.terms[0].front.x, r + t * ((1.0 - f) + inner), 0.003);
    EXPECT_NEAR(withLists.terms[1].back.x, r + t * ((1.0 - f) + inner), 0.003);
    // The mean field with the cube's counts (inner sides blocked whole): the adding solution with f = 1.
    EXPECT_NEAR(meanField.terms[0].back.x, t + r * t / (1.0 - r), 1e-6);
}

TEST(LeafNeighbours, TheSunScatteredBetweenTwoLayersIsTheAddingSolution) {
    // Two wide layers (20 x 20) 0.2 apart under a sun 30 degrees from the zenith: the top layer's front
    // gets D = cos 30 (its rays to the sun escape), the bottom one's D p, p = 0.2 tan 30 / 20 the strip
    // along one edge that the top does not cover. Between them, with the view factor f of the rays (the
    // rest is sky): the top's back sends R G_1 + T D, the bottom's front R (D p + G_2) (its back gets
    // nothing), G_1 = f R (D p + G_2), G_2 = f (R G_1 + T D):
    //   G_2 = (f T D + f^2 R^2 D p) / (1 - f^2 R^2),  and nothing on the outer sides.
    const scene::Scene s = layers({0.2f, 0.f}, 20.f);
    scene::LeafNeighbourSettings settings;
    settings.raysPerSide = 8192;
    scene::LeafLightNetwork network;
    network.coverage = {1.0, 1.0};
    network.lists = scene::leafNeighbourLists(s, network.coverage, settings);
    const double r = 0.5, t = 0.15;
    network.leaves.resize(2);
    for (BounceLeaf& leaf : network.leaves) {
        leaf.front = {glm::dvec3(0.0), 0.0, glm::dvec3(r), glm::dvec3(t)};
        leaf.back = leaf.front;
        leaf.area = 400.0;
    }
    const double theta = 30.0 * kPi / 180.0, d = std::cos(theta), p = 0.2 * std::tan(theta) / 20.0;
    const glm::dvec3 toSun(std::sin(theta), std::cos(theta), 0.0);
    const double f = parallelRectanglesViewFactor(20.0, 20.0, 0.2);
    const double g2 = (f * t * d + f * f * r * r * d * p) / (1.0 - f * f * r * r), g1 = f * r * (d * p + g2);
    const std::vector<glm::dvec3> sun = scene::neighbourSun(s, network, toSun, 4096);
    ASSERT_EQ(sun.size(), 4u);
    EXPECT_NEAR(sun[2].x, g2, 0.003);   // the bottom layer's front
    EXPECT_NEAR(sun[1].x, g1, 0.003);   // the top layer's back
    EXPECT_NEAR(sun[0].x, 0.0, 1e-12);
    EXPECT_NEAR(sun[3].x, 0.0, 1e-12);
    // The sun from below: the bottom layer's back is lit, the top one's only along the edge; by symmetry
    // the top's back now gets what the bottom's front got.
    const std::vector<glm::dvec3> fromBelow = scene::neighbourSun(s, network, -toSun, 4096);
    EXPECT_NEAR(fromBelow[1].x, g2, 0.003);
    EXPECT_NEAR(fromBelow[2].x, g1, 0.003);
    // One caster for both directions in turn (the renderer's, for a light that moves): the turned light's values.
    const scene::NeighbourSunCaster caster(s, std::make_shared<const scene::LeafLightNetwork>(network));
    const std::vector<glm::dvec3> above = caster.sun(toSun, 4096), turned = caster.sun(-toSun, 4096);
    EXPECT_NEAR(above[2].x, g2, 0.003);
    EXPECT_NEAR(turned[1].x, g2, 0.003);
    EXPECT_NEAR(turned[2].x, g1, 0.003);
    EXPECT_NEAR(turned[0].x, 0.0, 1e-12);
}

TEST(LeafNeighbours, TheGroundAndTheWoodALeafSeesSendTheSunThatReachesThem) {
    // Leaf 1 (1 x 1 at height 1, front up) over a 1 x 1 surface of albedo a directly below it, seen by the
    // leaf's back by the squares' view factor f. What reaches the back is a f times the sun on the
    // surface: with the sun overhead the leaf's own shadow covers the surface exactly (0); through its
    // holes (coverage 0.5) half of it; from 60 degrees off the zenith the shadow falls a full side
    // beside it (tan 60 > 1), so the surface is lit whole, by cos 60.
    const double a = 0.4, f = parallelRectanglesViewFactor(1.0, 1.0, 1.0);
    for (scene::SurfaceClass surface : {scene::SurfaceClass::Receiver, scene::SurfaceClass::Occluder}) {
        scene::Scene s = layers({1.f}, 1.f);
        scene::Material material;
        material.baseColor = glm::vec4(glm::vec3(float(a)), 1.f);
        s.materials.push_back(material);
        scene::Primitive below;
        below.name = surface == scene::SurfaceClass::Receiver ? "ground" : "wood";
        below.surface = surface;
        below.material = 1;
        addSquare(&below, 0.f, 1.f, 0);
        s.primitives.push_back(below);
        const double theta = 60.0 * kPi / 180.0;
        struct Case {
            double coverage;
            glm::dvec3 toSun;
            double expected;
        };
        for (const Case& c : {Case{1.0, {0.0, 1.0, 0.0}, 0.0}, Case{0.5, {0.0, 1.0, 0.0}, 0.5 * a * f},
                              Case{1.0, {std::sin(theta), std::cos(theta), 0.0}, std::cos(theta) * a * f}}) {
            scene::LeafLightNetwork network;
            network.coverage = {c.coverage};
            network.lists = scene::leafNeighbourLists(s, network.coverage, manyRays());
            network.leaves.resize(1);
            network.leaves[0].front = {glm::dvec3(0.0), 0.0, glm::dvec3(0.5), glm::dvec3(0.15)};
            network.leaves[0].back = network.leaves[0].front;
            network.leaves[0].area = 1.0;
            const std::vector<glm::dvec3> sun = scene::neighbourSun(s, network, c.toSun);
            ASSERT_EQ(sun.size(), 2u);
            EXPECT_NEAR(sun[1].x, c.expected, 0.004) << below.name << ", coverage " << c.coverage << ", sun y " << c.toSun.y;
            EXPECT_NEAR(sun[0].x, 0.0, 1e-12) << below.name;
        }
    }
}

}  // namespace
