// Stiff and extreme cases of the bake (label `stability`): the same sub-texel leaf set at world scales
// 1e-3 .. 1e4 (visible area vs the analytic unoccluded area, leaves that vanish at low resolution),
// leaves on the cube boundary and on pixel edges, coplanar ties, degenerate and edge-on triangles,
// occluder-only sets, one leaf, a point-sized set. Listed in docs/stability-cases.md.
#include <canopy/ambient.h>
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "leaf_fixtures.h"
#include "pass_fixtures.h"
#include "test_host.h"

using namespace canopy;

namespace {

struct Mesh : test::LeafMesh {
    // Parallelogram leaf c +- u +- v, front = u x v.
    uint32_t addQuad(const glm::dvec3& c, const glm::dvec3& u, const glm::dvec3& v) {
        const uint32_t id = ++leafCount;
        const uint32_t a = vertex(c - u - v, id), b = vertex(c + u - v, id), d = vertex(c + u + v, id), e = vertex(c - u + v, id);
        indices.insert(indices.end(), {a, b, d, a, d, e});
        return id;
    }
    uint32_t addTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, bool leaf = true) {
        const uint32_t id = leaf ? ++leafCount : 0u;
        const uint32_t i = vertex(a, id), j = vertex(b, id), k = vertex(c, id);
        indices.insert(indices.end(), {i, j, k});
        return id;
    }
};

using test::BakePtr;

class StiffBake : public test::ContextTest {
protected:
    BakePtr make(const Mesh& mesh, uint32_t resolution) {
        return test::makeBake(context.get(), {.geometry = mesh.desc(), .resolution = resolution});
    }
    // Bakes and returns [front, back] per leaf.
    std::vector<uint32_t> bakeCounts(Bake* bake, uint32_t leafCount) {
        test::runBake(bake);
        return test::readCounts(bake, leafCount);
    }
};

using test::faceIds;

void basisFor(const glm::dvec3& n, glm::dvec3* u, glm::dvec3* v) {
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    *u = glm::normalize(glm::cross(helper, n));
    *v = glm::cross(n, *u);
}

// Analytic unoccluded count of one side: area (|nx| + |ny| + |nz|) / texelArea.
double analyticSide(const glm::dvec3& u, const glm::dvec3& v, double texelArea) {
    const glm::dvec3 c = glm::cross(2.0 * u, 2.0 * v);
    return (std::abs(c.x) + std::abs(c.y) + std::abs(c.z)) / texelArea;
}

}  // namespace

// 60 randomly oriented leaves strung along the cube diagonal (no two overlap in any axis view, so
// the analytic unoccluded count is the exact reference), the same set at every scale. At N = 32 they
// are 0.1 .. 0.5 pixel wide (many vanish); at N = 256, 1 .. 4 pixels.
class StiffBakeScale : public StiffBake, public ::testing::WithParamInterface<double> {};
TEST_P(StiffBakeScale, SubTexelLeavesVisibleAreaError) {
    const double scale = GetParam();
    std::mt19937 rng(2008);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> size(0.1, 0.45);
    constexpr int kLeaves = 60;
    const double step = 1.0 / kLeaves;   // along each axis; the cube edge is ~1 (x scale)
    Mesh mesh;
    std::vector<std::pair<glm::dvec3, glm::dvec3>> halfEdges;
    const glm::dvec3 offset(0.3, -0.2, 0.1);
    for (int i = 0; i < kLeaves; ++i) {
        glm::dvec3 n(g(rng), g(rng), g(rng)), u, v;
        n = glm::normalize(n);
        basisFor(n, &u, &v);
        // Half edge s <= 0.45 step / sqrt 2: the leaf's projection stays inside its own step of the diagonal.
        const double s = size(rng) * step / std::sqrt(2.0);
        u *= s * scale;
        v *= s * scale;
        mesh.addQuad(scale * (offset + glm::dvec3((i + 0.5) * step)), u, v);
        halfEdges.push_back({u, v});
    }
    for (uint32_t resolution : {32u, 256u}) {
        BakePtr bake = make(mesh, resolution);
        ASSERT_TRUE(bake);
        const std::vector<uint32_t> counts = bakeCounts(bake.get(), mesh.leafCount);
        const BakeFraming f = bakeFraming(bake.get());
        ASSERT_TRUE(std::isfinite(f.texelArea) && f.texelArea > 0);
        // Pixel-centre reference (the rasteriser's sampling rule, computed here): per face and pixel,
        // is the centre inside the leaf's projected parallelogram, and on which side.
        static const glm::dvec3 kAxis[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        static const glm::dvec3 kRight[6] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
        static const glm::dvec3 kUp[6] = {{0, 1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
        std::vector<uint32_t> centreCounts(2 * kLeaves, 0);
        const glm::dvec3 cubeCentre(f.center[0], f.center[1], f.center[2]);
        for (int face = 0; face < 6; ++face) {
            for (int i = 0; i < kLeaves; ++i) {
                const glm::dvec3 c = scale * (offset + glm::dvec3((i + 0.5) * step));
                const glm::dvec3 u = halfEdges[i].first, v = halfEdges[i].second;
                const double facing = glm::dot(glm::cross(u, v), kAxis[face]);
                if (facing == 0.0) continue;
                const glm::dvec2 pu(glm::dot(u, kRight[face]), glm::dot(u, kUp[face]));
                const glm::dvec2 pv(glm::dot(v, kRight[face]), glm::dot(v, kUp[face]));
                const double det = pu.x * pv.y - pu.y * pv.x;
                for (uint32_t y = 0; y < f.faceSize; ++y)
                    for (uint32_t x = 0; x < f.faceSize; ++x) {
                        const glm::dvec3 p = cubeCentre + kRight[face] * (f.halfExtent * ((2.0 * x + 1.0) / f.faceSize - 1.0)) +
                                             kUp[face] * (f.halfExtent * (1.0 - (2.0 * y + 1.0) / f.faceSize));
                        const glm::dvec2 q(glm::dot(p - c, kRight[face]), glm::dot(p - c, kUp[face]));
                        const double a = (q.x * pv.y - q.y * pv.x) / det, b = (pu.x * q.y - pu.y * q.x) / det;
                        if (std::abs(a) <= 1.0 && std::abs(b) <= 1.0) ++centreCounts[2 * i + (facing > 0 ? 0 : 1)];
                    }
            }
        }
        uint32_t centreMismatch = 0, centreSum = 0;
        for (int k = 0; k < 2 * kLeaves; ++k) {
            centreMismatch += counts[k] != centreCounts[k];
            centreSum += centreCounts[k];
        }
        double expectedSum = 0, measuredSum = 0, absError = 0;
        uint32_t vanished = 0, overCount = 0;
        for (int i = 0; i < kLeaves; ++i) {
            const double expected = analyticSide(halfEdges[i].first, halfEdges[i].second, f.texelArea);
            for (int side = 0; side < 2; ++side) {
                const double got = counts[2 * i + side];
                expectedSum += expected;
                measuredSum += got;
                absError += std::abs(got - expected);
                vanished += got == 0;
                overCount += got > expected + 3.0 * std::sqrt(expected) + 6.0;
            }
        }
        const double cubeWaste = f.halfExtent / (0.5 * scale * (1.0 - 0.0)) - 1.0;   // margin vs the nominal cube
        std::printf("STIFF bake scale %g N=%u: pixel-centre reference total %u, %u sides differ from it\n", scale, resolution,
                    centreSum, centreMismatch);
        std::printf("STIFF bake scale %g N=%u: total visible %.0f vs analytic %.1f (relative %.3g), mean |error| per side "
                    "%.3f px, %u of %d sides vanished, halfExtent margin %.3g\n",
                    scale, resolution, measuredSum, expectedSum, (measuredSum - expectedSum) / expectedSum,
                    absError / (2 * kLeaves), vanished, 2 * kLeaves, cubeWaste);
        EXPECT_EQ(overCount, 0u) << "a side counted far more pixels than its area";
        // Bounds measured (docs/stability-cases.md) with a margin: the pixel-centre reference is met
        // but for centres on an edge; the analytic area is missed by sampling (sub-texel) and by the
        // correlation of this regular string of leaves with the pixel grid (+175% at N = 32, +7% at 256).
        if (resolution == 32) {
            EXPECT_LE(centreMismatch, 4u);
            EXPECT_LT(std::abs(measuredSum - expectedSum) / expectedSum, 4.0) << "measured 1.56 .. 3.5";
            EXPECT_GE(vanished, 90u) << "most sub-texel sides vanish at N = 32";
        } else {
            EXPECT_LE(centreMismatch, 2u);
            EXPECT_LT(std::abs(measuredSum - expectedSum) / expectedSum, 0.1) << "measured 0.025 .. 0.07";
            EXPECT_LE(vanished, 6u);
        }
    }
}
std::string scaleName(const ::testing::TestParamInfo<double>& info) {
    static const char* const kNames[] = {"1em3", "1em2", "1em1", "1", "1e1", "1e2", "1e3", "1e4"};
    return kNames[info.index];
}
INSTANTIATE_TEST_SUITE_P(Scales, StiffBakeScale, ::testing::Values(1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4), scaleName);

// Leaves lying exactly in the planes of the bounding cube's faces (z = min and z = max of the set)
// are seen in full by the face looking at them (the framing margin keeps them inside the depth range).
TEST_F(StiffBake, LeavesOnCubeFacePlanes) {
    Mesh mesh;
    const uint32_t top = mesh.addQuad({0, 0, 1}, {0.5, 0, 0}, {0, 0.5, 0});      // front +Z, at the max-z plane
    const uint32_t bottom = mesh.addQuad({0.2, 0.2, -1}, {0, 0.5, 0}, {0.5, 0, 0});  // front -Z, at the min-z plane
    mesh.addTriangle({-1, -1, 0}, {-0.99, -1, 0}, {-1, -0.99, 0}, false);
    mesh.addTriangle({1, 1, 0}, {0.99, 1, 0}, {1, 0.99, 0}, false);
    BakePtr bake = make(mesh, 64);
    ASSERT_TRUE(bake);
    const std::vector<uint32_t> counts = bakeCounts(bake.get(), mesh.leafCount);
    const BakeFraming f = bakeFraming(bake.get());
    const double full = 1.0 / f.texelArea, edge = 4.0 / std::sqrt(f.texelArea) + 4;
    EXPECT_NEAR(double(counts[2 * (top - 1)]), full, edge) << "front of the leaf on the max-z plane";
    EXPECT_NEAR(double(counts[2 * (bottom - 1)]), full, edge) << "front of the leaf on the min-z plane";
    EXPECT_NEAR(double(counts[2 * (top - 1) + 1]), 0.36 * full, edge) << "its back, past the 0.8 x 0.8 overlap";
    EXPECT_NEAR(double(counts[2 * (bottom - 1) + 1]), 0.36 * full, edge) << "the other's back, likewise";
}

// A square whose edges lie exactly on pixel edges covers exactly its area in pixels; one whose edges
// pass through pixel centres covers w x h by the top-left rule; two sharing such an edge sum to the union.
TEST_F(StiffBake, LeavesOnPixelEdgesAndCentres) {
    // The cube is fixed by two occluder anchors to [-1, 1]^3 (+ margin): read its framing first.
    Mesh anchors;
    anchors.addTriangle({-1, -1, -1}, {-0.999, -1, -1}, {-1, -0.999, -1}, false);
    anchors.addTriangle({1, 1, 1}, {0.999, 1, 1}, {1, 0.999, 1}, false);
    anchors.addQuad({0, 0, 0.9}, {0.01, 0, 0}, {0, 0.01, 0});
    BakePtr probe = make(anchors, 64);
    ASSERT_TRUE(probe);
    const BakeFraming f = bakeFraming(probe.get());
    const double px = 2.0 * f.halfExtent / f.faceSize;
    // Face 4 (+Z): right = +X, up = +Y, pixel x spans centre.x - h + [x, x+1) px.
    auto world = [&](double pxX, double pxY, double z) {
        return glm::dvec3(f.center[0] - f.halfExtent + pxX * px, f.center[1] + f.halfExtent - pxY * px, z);
    };
    Mesh mesh = anchors;
    // Edges on pixel edges: pixels [10, 18) x [10, 18) -> 64.
    const glm::dvec3 a0 = world(10, 10, 0.2), a1 = world(18, 18, 0.2);
    const uint32_t aligned = mesh.addQuad(0.5 * (a0 + a1), glm::dvec3(0.5 * (a1.x - a0.x), 0, 0), glm::dvec3(0, 0.5 * (a0.y - a1.y), 0));
    // Edges through centres: [30.5, 38.5] and [38.5, 46.5] x [30.5, 36.5] -> 8 x 6 each, 96 together.
    const glm::dvec3 b0 = world(30.5, 36.5, 0.4), b1 = world(38.5, 30.5, 0.4), c1 = world(46.5, 30.5, 0.5);
    const uint32_t left = mesh.addQuad(0.5 * (b0 + b1), glm::dvec3(0.5 * (b1.x - b0.x), 0, 0), glm::dvec3(0, 0.5 * (b1.y - b0.y), 0));
    const glm::dvec3 c0(b1.x, b0.y, 0.5);
    const uint32_t right = mesh.addQuad(0.5 * (c0 + c1), glm::dvec3(0.5 * (c1.x - c0.x), 0, 0), glm::dvec3(0, 0.5 * (c1.y - c0.y), 0));
    BakePtr bake = make(mesh, 64);
    ASSERT_TRUE(bake);
    const BakeFraming g = bakeFraming(bake.get());
    ASSERT_EQ(g.halfExtent, f.halfExtent) << "precondition: same framing";
    bakeCounts(bake.get(), mesh.leafCount);
    const std::vector<uint32_t> ids = faceIds(bake.get(), 4);
    auto countId = [&](uint32_t leaf) { return size_t(std::count(ids.begin(), ids.end(), leaf << 1)); };
    EXPECT_EQ(countId(aligned), 64u) << "edges on pixel edges";
    EXPECT_EQ(countId(left) + countId(right), 96u) << "edges through centres: shared edge counted once";
    EXPECT_EQ(countId(left), 48u);
    EXPECT_EQ(countId(right), 48u);
}

// Two identical coplanar leaves: the depth test (LESS) keeps one per pixel. The counts of the pair sum
// to the pixels one leaf covers; which one wins is printed (the first drawn, by primitive order).
TEST_F(StiffBake, CoplanarOverlappingLeavesTie) {
    Mesh mesh;
    mesh.addTriangle({-1, -1, -1}, {-0.99, -1, -1}, {-1, -0.99, -1}, false);
    mesh.addTriangle({1, 1, 1}, {0.99, 1, 1}, {1, 0.99, 1}, false);
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.2, 0.3, 1.0));
    glm::dvec3 u, v;
    basisFor(n, &u, &v);
    const uint32_t first = mesh.addQuad({0.1, 0, 0}, 0.4 * u, 0.3 * v);
    const uint32_t second = mesh.addQuad({0.1, 0, 0}, 0.4 * u, 0.3 * v);
    Mesh single;
    single.addTriangle({-1, -1, -1}, {-0.99, -1, -1}, {-1, -0.99, -1}, false);
    single.addTriangle({1, 1, 1}, {0.99, 1, 1}, {1, 0.99, 1}, false);
    single.addQuad({0.1, 0, 0}, 0.4 * u, 0.3 * v);
    BakePtr pairBake = make(mesh, 64), singleBake = make(single, 64);
    ASSERT_TRUE(pairBake && singleBake);
    const std::vector<uint32_t> pair = bakeCounts(pairBake.get(), mesh.leafCount);
    const std::vector<uint32_t> one = bakeCounts(singleBake.get(), 1);
    for (int side = 0; side < 2; ++side) {
        EXPECT_EQ(pair[2 * (first - 1) + side] + pair[2 * (second - 1) + side], one[side]) << "side " << side;
        EXPECT_GT(one[side], 100u);
    }
    std::printf("STIFF coplanar tie: first leaf %u+%u px, second %u+%u px (single leaf %u+%u)\n", pair[0], pair[1], pair[2],
                pair[3], one[0], one[1]);
}

// Zero-area leaf triangles (collinear, a point, a repeated vertex): no crash, count 0; a normal leaf
// beside them is unaffected.
TEST_F(StiffBake, DegenerateTrianglesCountZero) {
    Mesh mesh;
    const uint32_t real = mesh.addQuad({0, 0, 0}, {0.5, 0, 0}, {0, 0.5, 0});
    const uint32_t collinear = mesh.addTriangle({-1, -1, -1}, {0, 0, 0.5}, {1, 1, 2});
    const uint32_t point = mesh.addTriangle({0.3, 0.3, 0.8}, {0.3, 0.3, 0.8}, {0.3, 0.3, 0.8});
    const uint32_t repeated = mesh.addTriangle({-0.5, 0.9, 0.7}, {-0.5, 0.9, 0.7}, {0.4, -0.2, 0.3});
    BakePtr bake = make(mesh, 64);
    ASSERT_TRUE(bake);
    const std::vector<uint32_t> counts = bakeCounts(bake.get(), mesh.leafCount);
    for (uint32_t leaf : {collinear, point, repeated}) {
        EXPECT_EQ(counts[2 * (leaf - 1)], 0u) << "leaf " << leaf;
        EXPECT_EQ(counts[2 * (leaf - 1) + 1], 0u) << "leaf " << leaf;
    }
    const BakeFraming f = bakeFraming(bake.get());
    EXPECT_NEAR(double(counts[2 * (real - 1)]), 1.0 / f.texelArea, 4.0 / std::sqrt(f.texelArea) + 4);
    // Eq. 3 on these counts: zero-area leaves have V0 = 0 -> terms 0, finite.
    std::vector<LeafSample> samples(mesh.leafCount);
    for (uint32_t l = 0; l < mesh.leafCount; ++l) {
        samples[l].visibleFront = counts[2 * l];
        samples[l].visibleBack = counts[2 * l + 1];
        samples[l].area = l == real - 1 ? 1.0 : 0.0;
    }
    std::vector<AmbientTerm> out;
    std::string error;
    ASSERT_EQ(computeAmbient(AmbientParams{}, Environment::constant({1, 1, 1}), samples, f.texelArea, &out, &error),
              Result::Success)
        << error;
    for (uint32_t l = 1; l < mesh.leafCount; ++l) EXPECT_EQ(out[l].front.x, 0.0);
    EXPECT_NEAR(out[0].front.x, 1.0, 0.1);
}

// A leaf in an axis plane is edge-on to four views: only the two views along its normal see it, and
// the count of each side matches its area (|nx| + |ny| + |nz| = 1).
TEST_F(StiffBake, EdgeOnLeafSeenByTwoViewsOnly) {
    Mesh mesh;
    mesh.addTriangle({-1, -1, -1}, {-0.99, -1, -1}, {-1, -0.99, -1}, false);
    mesh.addTriangle({1, 1, 1}, {0.99, 1, 1}, {1, 0.99, 1}, false);
    const uint32_t leaf = mesh.addQuad({0.1, 0.2, 0.3}, {0, 0.4, 0}, {0, 0, 0.4});   // normal +X
    BakePtr bake = make(mesh, 64);
    ASSERT_TRUE(bake);
    const std::vector<uint32_t> counts = bakeCounts(bake.get(), mesh.leafCount);
    for (uint32_t face = 2; face < 6; ++face) {
        const std::vector<uint32_t> ids = faceIds(bake.get(), face);
        EXPECT_EQ(std::count_if(ids.begin(), ids.end(), [&](uint32_t id) { return id >> 1 == leaf; }), 0) << "face " << face;
    }
    const BakeFraming f = bakeFraming(bake.get());
    EXPECT_NEAR(double(counts[0]), 0.64 / f.texelArea, 3.2 / std::sqrt(f.texelArea) + 4);
    EXPECT_NEAR(double(counts[1]), 0.64 / f.texelArea, 3.2 / std::sqrt(f.texelArea) + 4);
}

// Occluders only (leafCount 0): the bake either works (no counts) or refuses with a message.
TEST_F(StiffBake, OccludersOnlyWorksOrRefusesClearly) {
    Mesh mesh;
    mesh.addTriangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, false);
    mesh.addTriangle({0, 0, 1}, {1, 0, 1}, {0, 1, 1}, false);
    BakeDesc desc;
    desc.geometry = mesh.desc();
    desc.resolution = 16;
    Bake* raw = nullptr;
    test::clearCanopyMessages();
    const Result r = createBake(context.get(), desc, &raw);
    BakePtr bake(raw);
    std::printf("STIFF occluders-only bake: %s\n", resultString(r));
    if (r == Result::Success) {
        Result recorded = Result::VulkanError;
        ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { recorded = recordBake(bake.get(), cmd); }),
                  VK_SUCCESS);
        EXPECT_EQ(recorded, Result::Success);
        EXPECT_EQ(readBakeCounts(bake.get(), nullptr, 0), Result::Success);
    } else {
        EXPECT_EQ(r, Result::InvalidArgument);
        EXPECT_FALSE(test::canopyMessages().empty());
    }
}

// One leaf alone: the bounding box is flat (zero thickness on z); the cube still frames it and each
// side's count matches its area.
TEST_F(StiffBake, SingleLeafFlatBounds) {
    Mesh mesh;
    mesh.addQuad({5, -3, 2}, {0.25, 0, 0}, {0, 0.5, 0});
    BakePtr bake = make(mesh, 32);
    ASSERT_TRUE(bake);
    const std::vector<uint32_t> counts = bakeCounts(bake.get(), 1);
    const BakeFraming f = bakeFraming(bake.get());
    EXPECT_TRUE(std::isfinite(f.halfExtent) && f.halfExtent >= 0.5f);
    EXPECT_NEAR(double(counts[0]), 0.5 / f.texelArea, 3.0 / std::sqrt(f.texelArea) + 4);
    EXPECT_NEAR(double(counts[1]), 0.5 / f.texelArea, 3.0 / std::sqrt(f.texelArea) + 4);
}

// Every vertex at one point: zero-size bounds. The framing stays finite and positive, counts 0.
TEST_F(StiffBake, PointSizedSet) {
    Mesh mesh;
    mesh.addTriangle({1e3, 1e3, 1e3}, {1e3, 1e3, 1e3}, {1e3, 1e3, 1e3});
    mesh.addTriangle({1e3, 1e3, 1e3}, {1e3, 1e3, 1e3}, {1e3, 1e3, 1e3});
    BakePtr bake = make(mesh, 16);
    ASSERT_TRUE(bake);
    const std::vector<uint32_t> counts = bakeCounts(bake.get(), 2);
    const BakeFraming f = bakeFraming(bake.get());
    EXPECT_TRUE(std::isfinite(f.halfExtent) && f.halfExtent > 0.f);
    EXPECT_TRUE(std::isfinite(f.texelArea) && f.texelArea > 0.f);
    for (uint32_t c : counts) EXPECT_EQ(c, 0u);
}
