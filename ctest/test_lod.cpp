// Level of detail on the CPU (canopy/lod.h): the leaf order's prefixes are spread and follow the leaf
// density (statistics on the kept leaves' positions against the full set, compared with random
// subsets of the same size and with the procedural tree's own leaf order); the reordered index
// buffer holds the leaves in that order; the levels' growth and count weight conserve the leaf area
// and the opacity-weighted area, and are exactly 1 at full detail; the level choice from distance
// and projected size, at 0 m and 1e5 m, for a tree of one leaf; bad settings refused by name.
#include <canopy/lod.h>
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <vector>

using namespace canopy;
using namespace canopy::scene;

namespace {

CanopyGeometry treeGeometry(uint32_t leaves, uint32_t seed = 3) {
    ProceduralTreeParams p;
    p.leafCount = leaves;
    p.seed = seed;
    p.ground = false;
    return buildCanopyGeometry(makeProceduralTree(p), false);
}

// Leaf centres (the mean of each leaf's vertices), by 0-based leaf index.
std::vector<glm::vec3> leafCentres(const CanopyGeometry& g) {
    std::vector<glm::dvec4> sum(g.leafCount, glm::dvec4(0.0));
    for (size_t v = 0; v < g.leafIds.size(); ++v)
        if (g.leafIds[v] > 0) sum[g.leafIds[v] - 1] += glm::dvec4(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2], 1.0);
    std::vector<glm::vec3> out;
    for (const glm::dvec4& s : sum) out.push_back(glm::vec3(glm::dvec3(s) / std::max(s.w, 1.0)));
    return out;
}

// How well `kept` (indices into `all`) stands for all:
//   coverage: the mean distance from a leaf to the nearest kept one;
//   spread: the mean distance from a kept leaf to the nearest other kept one (clumps make it small);
//   density: over 400 balls about random leaves holding 1/16 .. 1/4 of the leaves, the mean of
//     |kept in ball - k n/N| / sqrt(k n/N): about 0.8 for a random subset (binomial), near 0 for a
//     sample that follows the leaf density region by region.
struct Spread {
    double coverage = 0, spread = 0, density = 0;
};
Spread spreadOf(const std::vector<glm::vec3>& all, const std::vector<uint32_t>& kept) {
    Spread s;
    for (const glm::vec3& p : all) {
        double nearest = INFINITY;
        for (uint32_t k : kept) nearest = std::min(nearest, double(glm::length(all[k] - p)));
        s.coverage += nearest / double(all.size());
    }
    for (uint32_t a : kept) {
        double nearest = INFINITY;
        for (uint32_t b : kept)
            if (a != b) nearest = std::min(nearest, double(glm::length(all[a] - all[b])));
        s.spread += nearest / double(kept.size());
    }
    std::mt19937 rng(99);
    std::vector<double> distance(all.size());
    for (int ball = 0; ball < 400; ++ball) {
        const glm::vec3 centre = all[rng() % all.size()];
        for (size_t i = 0; i < all.size(); ++i) distance[i] = glm::length(all[i] - centre);
        std::vector<double> sorted = distance;
        const size_t holds = all.size() / 16 + size_t(rng() % (all.size() / 4 - all.size() / 16));
        std::nth_element(sorted.begin(), sorted.begin() + long(holds), sorted.end());
        const double radius = sorted[holds];
        double inAll = 0, inKept = 0;
        for (size_t i = 0; i < all.size(); ++i) inAll += distance[i] < radius ? 1 : 0;
        for (uint32_t k : kept) inKept += distance[k] < radius ? 1 : 0;
        const double expected = inAll * double(kept.size()) / double(all.size());
        s.density += std::abs(inKept - expected) / std::sqrt(expected) / 400.0;
    }
    return s;
}

}  // namespace

TEST(LeafOrder, IsAPermutationForAnyCount) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (uint32_t n : {0u, 1u, 2u, 3u, 7u, 64u, 1000u, 1025u}) {
        std::vector<glm::vec3> centres(n);
        for (glm::vec3& c : centres) c = {u(rng), u(rng), u(rng)};
        const std::vector<uint32_t> order = spreadLeafOrder(centres);
        ASSERT_EQ(order.size(), n);
        std::vector<uint32_t> sorted = order;
        std::sort(sorted.begin(), sorted.end());
        for (uint32_t i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i) << "n = " << n;
    }
    // Every centre the same point (a degenerate crown), and huge coordinates: still a permutation.
    for (glm::vec3 where : {glm::vec3(0.f), glm::vec3(1e30f, -1e30f, 3.f)}) {
        const std::vector<uint32_t> order = spreadLeafOrder(std::vector<glm::vec3>(500, where));
        std::set<uint32_t> seen(order.begin(), order.end());
        EXPECT_EQ(seen.size(), 500u);
    }
}

// The statistic of the issue: prefixes of the order against random subsets of the same size (the mean
// over 8 draws) and against the procedural tree's own leaf order (leaves generated branch by branch).
TEST(LeafOrder, PrefixesAreSpreadAndFollowTheDensity) {
    const CanopyGeometry g = treeGeometry(2000);
    const std::vector<glm::vec3> centres = leafCentres(g);
    const std::vector<uint32_t> order = spreadLeafOrder(centres);
    std::mt19937 rng(11);
    for (uint32_t k : {25u, 62u, 125u, 250u, 500u, 1000u}) {
        SCOPED_TRACE(testing::Message() << "k = " << k);
        const Spread ours = spreadOf(centres, std::vector<uint32_t>(order.begin(), order.begin() + k));
        std::vector<uint32_t> identity(k);
        std::iota(identity.begin(), identity.end(), 0u);
        const Spread given = spreadOf(centres, identity);
        Spread random;
        for (int draw = 0; draw < 8; ++draw) {
            std::vector<uint32_t> all(centres.size());
            std::iota(all.begin(), all.end(), 0u);
            std::shuffle(all.begin(), all.end(), rng);
            const Spread s = spreadOf(centres, std::vector<uint32_t>(all.begin(), all.begin() + k));
            random.coverage += s.coverage / 8, random.spread += s.spread / 8, random.density += s.density / 8;
        }
        std::printf("k=%u coverage ours/random/given %.4f/%.4f/%.4f  spread %.4f/%.4f/%.4f  density %.3f/%.3f/%.3f\n", k,
                    ours.coverage, random.coverage, given.coverage, ours.spread, random.spread, given.spread, ours.density,
                    random.density, given.density);
        // Measured (2000 leaves, seed 3): coverage 0.83-0.94 of random, spread 1.10-1.24, density
        // 0.37-0.86 (0.86 at k = 25, where a ball holds 1.5-6 kept leaves and integers limit any sample).
        EXPECT_LT(ours.coverage, 0.96 * random.coverage) << "the prefix covers the crown no better than a random subset";
        EXPECT_GT(ours.spread, 1.07 * random.spread) << "the prefix clumps as a random subset does";
        EXPECT_LT(ours.density, (k < 50 ? 0.92 : 0.6) * random.density) << "the prefix does not follow the leaf density better than chance";
        EXPECT_LT(ours.coverage, given.coverage);
        EXPECT_LT(ours.density, given.density);
    }
}

TEST(LeafOrder, ReorderedIndicesHoldTheLeavesInOrder) {
    CanopyGeometry g = treeGeometry(600);
    // Mixed transparency, so the opacity-weighted sums differ from the areas.
    g.leafTransparency.resize(g.leafCount);
    for (uint32_t l = 0; l < g.leafCount; ++l) g.leafTransparency[l] = float(l % 7) / 8.f;
    std::multiset<std::vector<uint32_t>> before;
    for (size_t t = 0; t < g.indices.size(); t += 3) before.insert({g.indices[t], g.indices[t + 1], g.indices[t + 2]});
    const FoliageLod lod = orderFoliageForLod(g);
    ASSERT_EQ(lod.leafCount, g.leafCount);
    ASSERT_EQ(lod.prefixIndices.back(), g.indices.size());
    std::multiset<std::vector<uint32_t>> after;
    for (size_t t = 0; t < g.indices.size(); t += 3) after.insert({g.indices[t], g.indices[t + 1], g.indices[t + 2]});
    EXPECT_TRUE(before == after) << "the triangles themselves changed";
    // Index range [prefixIndices[r], prefixIndices[r+1]) is exactly leaf order[r]'s triangles.
    for (uint32_t r = 0; r < lod.leafCount; ++r) {
        ASSERT_GT(lod.prefixIndices[r + 1], lod.prefixIndices[r]) << "leaf of rank " << r << " has no triangles";
        for (uint32_t i = lod.prefixIndices[r]; i < lod.prefixIndices[r + 1]; ++i)
            ASSERT_EQ(g.leafIds[g.indices[i]], lod.order[r]) << "rank " << r;
        EXPECT_GT(lod.prefixArea[r + 1], lod.prefixArea[r]);
        EXPECT_GE(lod.prefixOpacityArea[r + 1], lod.prefixOpacityArea[r]);
    }
    // The procedural leaf is a square of edge leafSize (0.18 by default).
    EXPECT_NEAR(lod.leafSize, 0.18f, 0.01f);
    EXPECT_GT(lod.leafRadius, 0.18f * 0.70f);
    EXPECT_LT(lod.leafRadius, 0.18f * 0.72f);
    EXPECT_GT(lod.crownRadius, 1.f);
    // The same reordering applied to a second copy (another vertex numbering: shifted by 10).
    CanopyGeometry original = treeGeometry(600);
    std::vector<uint32_t> shifted = original.indices, leafIds(10, 0);
    for (uint32_t& i : shifted) i += 10;
    leafIds.insert(leafIds.end(), original.leafIds.begin(), original.leafIds.end());
    reorderTrianglesByLeafOrder(shifted, leafIds, lod.order);
    for (size_t i = 0; i < shifted.size(); ++i) ASSERT_EQ(shifted[i], g.indices[i] + 10);
}

TEST(LodLevel, GrowthAndWeightConserveAreaAndOpacity) {
    CanopyGeometry g = treeGeometry(1000);
    g.leafTransparency.assign(g.leafCount, 0.3f);
    for (uint32_t l = 0; l < g.leafCount; l += 3) g.leafTransparency[l] = 0.8f;
    const FoliageLod lod = orderFoliageForLod(g);
    const LodLevel full = lodLevel(lod, lod.leafCount);
    EXPECT_EQ(full.indexCount, uint32_t(g.indices.size()));
    EXPECT_EQ(full.leafGrowth, 1.f) << "full detail must be exactly the mesh as given";
    EXPECT_EQ(full.countWeightScale, 1.f);
    for (uint32_t k : {1u, 2u, 10u, 100u, 999u}) {
        const LodLevel l = lodLevel(lod, k);
        EXPECT_EQ(l.leaves, k);
        EXPECT_EQ(l.indexCount, lod.prefixIndices[k]);
        const double g2 = double(l.leafGrowth) * l.leafGrowth;
        if (l.leafGrowth < kMaxLodGrowth) {
            EXPECT_NEAR(g2 * lod.prefixArea[k], lod.prefixArea.back(), 1e-5 * lod.prefixArea.back());
        }
        EXPECT_NEAR(double(l.countWeightScale) * g2 * lod.prefixOpacityArea[k], lod.prefixOpacityArea.back(),
                    1e-5 * lod.prefixOpacityArea.back());
    }
    // The one-leaf level of a 1000-leaf tree grows 31.6x (below the cap); clamped counts stay in range.
    EXPECT_NEAR(lodLevel(lod, 1).leafGrowth, std::sqrt(1000.f), 1.5f);
    EXPECT_EQ(lodLevel(lod, 0).leaves, 1u);
    EXPECT_EQ(lodLevel(lod, 5000).leaves, lod.leafCount);
}

TEST(LodLevel, ChoiceFromDistanceAndProjectedSize) {
    CanopyGeometry g = treeGeometry(2000);
    const FoliageLod lod = orderFoliageForLod(g);
    LodSettings s;
    s.fullDetailPixels = 4.f;
    s.lowestDetailPixels = 0.5f;
    ASSERT_EQ(lodSettingsError(s), "");
    const float tanHalf = 0.5f, height = 720.f;
    // A 0.18 m leaf at 1280x720, tan(fov/2) 0.5: 130 / d pixels, full detail to 32 m.
    EXPECT_NEAR(lodLeafPixels(lod, 1.f, 10.f, tanHalf, height), 0.18f * 720.f / 10.f, 0.2f);
    EXPECT_EQ(lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, 30.f, tanHalf, height)), 0u);
    uint32_t previous = 0, previousLeaves = lod.leafCount;
    for (float d : {35.f, 50.f, 100.f, 200.f, 400.f, 1000.f}) {
        const uint32_t level = lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, d, tanHalf, height));
        const uint32_t leaves = lodLevelLeaves(lod, s, level);
        std::printf("distance %.0f m: level %u, %u leaves, growth %.3f\n", double(d), level, leaves, double(lodLevel(lod, leaves).leafGrowth));
        EXPECT_GE(level, previous);
        EXPECT_LE(leaves, previousLeaves);
        // Never fewer leaves than N (p / full)^2 asks for, and not many more (one quantisation step).
        const double p = lodLeafPixels(lod, 1.f, d, tanHalf, height);
        const double wanted = std::max(double(lod.leafCount) * std::pow(std::max(p, 0.5) / 4.0, 2.0), 1.0);
        EXPECT_GE(double(leaves) + 1e-9, std::min(wanted, double(lod.leafCount)));
        EXPECT_LE(double(leaves), std::ceil(wanted * std::exp2(0.25)) + 1);
        previous = level, previousLeaves = leaves;
    }
    // Far enough, the level stops at N (lowest / full)^2 = N / 64.
    const uint32_t far = lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, 1e5f, tanHalf, height));
    EXPECT_EQ(lodLevelLeaves(lod, s, far), uint32_t(std::ceil(2000.0 / 64.0)));
    EXPECT_LE(lodLevel(lod, lodLevelLeaves(lod, s, far)).leafGrowth, 8.05f);
    // At 0 m (the camera in the crown) and at a NaN size: full detail; a bigger instance keeps more leaves.
    const float inside[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    EXPECT_EQ(lodDistance(lod, inside, lod.crownCentre), 0.f);
    EXPECT_EQ(lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, 0.f, tanHalf, height)), 0u);
    EXPECT_EQ(lodLevelIndex(lod, s, std::nanf("")), 0u);
    EXPECT_LT(lodLevelIndex(lod, s, lodLeafPixels(lod, 2.f, 100.f, tanHalf, height)),
              lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, 100.f, tanHalf, height)));
    const float far1e5[12] = {2, 0, 0, 1e5f, 0, 2, 0, 0, 0, 0, 2, 0};
    EXPECT_NEAR(lodDistance(lod, far1e5, glm::vec3(0.f)), 1e5f, 20.f);
    EXPECT_EQ(lodInstanceScale(far1e5), 2.f);
    // The light pass's own level: never finer than shading's, coarser where texels are large.
    s.lightTexels = 2.f;
    EXPECT_EQ(lodLightLevelIndex(lod, s, 0, 1.f, 0.01f), 0u) << "0.18 m leaves on 1 cm texels: full detail";
    EXPECT_GT(lodLightLevelIndex(lod, s, 0, 1.f, 0.5f), 0u) << "0.18 m leaves on 0.5 m texels: fewer leaves";
    EXPECT_EQ(lodLightLevelIndex(lod, s, 7, 1.f, 0.01f), 7u);
    s.lightFollowsShading = false;
    EXPECT_EQ(lodLightLevelIndex(lod, s, 7, 1.f, 0.01f), 0u) << "its own level may keep leaves shading drops";
    EXPECT_EQ(lodLightLevelIndex(lod, s, 0, 1.f, 0.5f), lodLightLevelIndex(lod, s, 9, 1.f, 0.5f));
}

TEST(LodLevel, OneLeafTree) {
    CanopyGeometry g = treeGeometry(1);
    ASSERT_EQ(g.leafCount, 1u);
    const FoliageLod lod = orderFoliageForLod(g);
    LodSettings s;
    for (float d : {0.f, 1.f, 1e5f, INFINITY}) {
        const uint32_t level = lodLevelIndex(lod, s, lodLeafPixels(lod, 1.f, d, 0.5f, 720.f));
        EXPECT_EQ(lodLevelLeaves(lod, s, level), 1u);
        const LodLevel l = lodLevel(lod, lodLevelLeaves(lod, s, level));
        EXPECT_EQ(l.leafGrowth, 1.f);
        EXPECT_EQ(l.countWeightScale, 1.f);
        EXPECT_EQ(l.indexCount, uint32_t(g.indices.size()));
    }
    // An empty table (no leaves) gives an empty level, never a division by zero.
    const LodLevel none = lodLevel(FoliageLod{}, 3);
    EXPECT_EQ(none.indexCount, 0u);
}

TEST(LodLevel, BadSettingsAreRefusedByName) {
    auto error = [](auto edit) {
        LodSettings s;
        edit(s);
        return lodSettingsError(s);
    };
    EXPECT_EQ(error([](LodSettings&) {}), "");
    EXPECT_NE(error([](LodSettings& s) { s.fullDetailPixels = std::nanf(""); }).find("fullDetailPixels"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.fullDetailPixels = INFINITY; }).find("fullDetailPixels"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.fullDetailPixels = 0.f; }).find("fullDetailPixels"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.lowestDetailPixels = std::nanf(""); }).find("lowestDetailPixels"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.lowestDetailPixels = -1.f; }).find("lowestDetailPixels"), std::string::npos);
    const std::string inverted = error([](LodSettings& s) { s.lowestDetailPixels = 9.f; });
    EXPECT_NE(inverted.find("inverted"), std::string::npos) << inverted;
    EXPECT_EQ(inverted.find("nan"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.lightTexels = std::nanf(""); }).find("lightTexels"), std::string::npos);
    EXPECT_NE(error([](LodSettings& s) { s.levelsPerOctave = 0; }).find("levelsPerOctave"), std::string::npos);
    for (const std::string& e : {error([](LodSettings& s) { s.fullDetailPixels = std::nanf(""); }),
                                 error([](LodSettings& s) { s.lightTexels = -INFINITY; })}) {
        EXPECT_EQ(e.find("nan"), std::string::npos) << e;
        EXPECT_EQ(e.find("inf"), std::string::npos) << e;
    }
}
