// The bake (paper sect. 3.1): ID cube raster + count pass.
// Checked against the independent CPU ray caster (ctest/reference) pixel by pixel, against
// analytic projected areas, and the count pass against a histogram of the ID images it read.
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "leaf_fixtures.h"
#include "pass_fixtures.h"
#include "ray_cast.h"
#include "test_host.h"

using namespace canopy;
namespace ref = canopy::reference;

namespace {

// ---- scene building ----
struct TestMesh : test::LeafMesh {
    uint32_t addVertex(const glm::dvec3& p, glm::dvec2 uv, uint32_t leafId, uint32_t mask) {
        positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
        texcoords.insert(texcoords.end(), {float(uv.x), float(uv.y)});
        leafIds.push_back(leafId);
        maskLayers.push_back(mask);
        return uint32_t(leafIds.size() - 1);
    }
    // A parallelogram leaf centred at c with half-edge vectors u, v; front = u x v side
    // (counter-clockwise seen from there). uv (0,0) at c - u - v, (1,1) at c + u + v.
    uint32_t addQuad(const glm::dvec3& c, const glm::dvec3& u, const glm::dvec3& v, uint32_t mask = kNoMask) {
        const uint32_t id = ++leafCount;
        const uint32_t a = addVertex(c - u - v, {0, 0}, id, mask);
        const uint32_t b = addVertex(c + u - v, {1, 0}, id, mask);
        const uint32_t d = addVertex(c + u + v, {1, 1}, id, mask);
        const uint32_t e = addVertex(c - u + v, {0, 1}, id, mask);
        indices.insert(indices.end(), {a, b, d, a, d, e});
        return id;
    }
    void addOccluderTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
        const uint32_t i = addVertex(a, {0, 0}, 0, kNoMask);
        const uint32_t j = addVertex(b, {0, 0}, 0, kNoMask);
        const uint32_t k = addVertex(c, {0, 0}, 0, kNoMask);
        indices.insert(indices.end(), {i, j, k});
    }
    // Closed axis-aligned box occluder (12 triangles).
    void addBox(const glm::dvec3& lo, const glm::dvec3& hi) {
        glm::dvec3 corner[8];
        for (int i = 0; i < 8; ++i) corner[i] = {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
        const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
        for (const auto& f : faces) {
            addOccluderTriangle(corner[f[0]], corner[f[1]], corner[f[2]]);
            addOccluderTriangle(corner[f[0]], corner[f[2]], corner[f[3]]);
        }
    }
    // Two tiny occluder triangles at (-1,-1,-1) and (1,1,1): the bake cube becomes [-1, 1]^3.
    void addFramingAnchors() {
        addOccluderTriangle({-1, -1, -1}, {-0.99, -1, -1}, {-1, -0.99, -1});
        addOccluderTriangle({1, 1, 1}, {0.99, 1, 1}, {1, 0.99, 1});
    }
    std::vector<ref::Triangle> triangles() const { return ref::trianglesFrom(positions, indices, leafIds); }
};

// ---- the documented view convention (canopy.h, BakeFraming), restated independently ----
struct View {
    glm::dvec3 axis, right, up;
};
const View kViews[6] = {
    {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},
    {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
};

glm::dvec3 centreOf(const BakeFraming& f) { return {f.center[0], f.center[1], f.center[2]}; }

glm::dvec3 pixelCentre(const BakeFraming& f, int face, uint32_t x, uint32_t y) {
    const double h = f.halfExtent, s = f.faceSize;
    return centreOf(f) + kViews[face].right * (h * ((2.0 * x + 1.0) / s - 1.0)) +
           kViews[face].up * (h * (1.0 - (2.0 * y + 1.0) / s));
}
// Continuous pixel coordinates of a world point (pixel i spans [i, i+1)).
glm::dvec2 toPixel(const BakeFraming& f, int face, const glm::dvec3& p) {
    const glm::dvec3 d = p - centreOf(f);
    const double h = f.halfExtent, s = f.faceSize;
    return {(glm::dot(d, kViews[face].right) / h + 1.0) * 0.5 * s, (1.0 - glm::dot(d, kViews[face].up) / h) * 0.5 * s};
}

uint32_t encodeId(uint32_t leafId, bool front) { return leafId == 0 ? 0u : ((leafId << 1) | (front ? 0u : 1u)); }

// ---- running the module ----
using test::BakePtr;

BakePtr makeBake(Context* context, const TestMesh& mesh, uint32_t resolution, uint32_t supersample = 1,
                 const AlphaMaskDesc& masks = {}) {
    return test::makeBake(context, {.geometry = mesh.desc(), .masks = masks, .resolution = resolution, .supersample = supersample});
}

using test::faceIds;
using test::readCounts;
using test::runBake;

// Histogram of one face's ids into per-leaf-side counts [2 * (leafId - 1) + back].
void accumulate(const std::vector<uint32_t>& ids, std::vector<uint32_t>* counts) {
    for (uint32_t id : ids)
        if (id >= 2 && id / 2 - 1 < counts->size() / 2) ++(*counts)[id - 2];
}

size_t countOf(const std::vector<uint32_t>& ids, uint32_t id) { return size_t(std::count(ids.begin(), ids.end(), id)); }

glm::dvec3 randomUnit(std::mt19937& rng) {
    std::normal_distribution<double> g;
    for (;;) {
        const glm::dvec3 v(g(rng), g(rng), g(rng));
        if (glm::length(v) > 1e-3) return glm::normalize(v);
    }
}
void basisFor(const glm::dvec3& n, glm::dvec3* u, glm::dvec3* v) {
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    *u = glm::normalize(glm::cross(helper, n));
    *v = glm::cross(n, *u);   // u x v = n
}

// Projected perimeter of a parallelogram leaf on a face, in pixels (the edge-pixel bound).
double projectedPerimeterPixels(const BakeFraming& f, int face, const glm::dvec3& u, const glm::dvec3& v) {
    const double texel = 2.0 * f.halfExtent / f.faceSize;
    const auto proj = [&](const glm::dvec3& e) { return e - kViews[face].axis * glm::dot(e, kViews[face].axis); };
    return 2.0 * (glm::length(proj(2.0 * u)) + glm::length(proj(2.0 * v))) / texel;
}

class BakeTest : public test::ContextTest {};

}  // namespace

// One leaf, nothing in front: each face holds exactly the side facing it, with the projected area.
TEST_F(BakeTest, UnoccludedTiltedLeafMatchesProjectedAreaOnEveryFace) {
    for (uint32_t supersample : {1u, 2u}) {
        SCOPED_TRACE("supersample " + std::to_string(supersample));
        TestMesh mesh;
        mesh.addFramingAnchors();
        const glm::dvec3 n = glm::normalize(glm::dvec3(1.0, -2.0, 3.0));
        glm::dvec3 u, v;
        basisFor(n, &u, &v);
        u *= 0.4;
        v *= 0.3;
        const uint32_t leaf = mesh.addQuad({0.1, -0.05, 0.02}, u, v);
        BakePtr bake = makeBake(context.get(), mesh, 48, supersample);
        ASSERT_NE(bake, nullptr);
        runBake(bake.get());
        const BakeFraming f = bakeFraming(bake.get());
        EXPECT_EQ(f.faceSize, 48 * supersample);
        EXPECT_NEAR(f.halfExtent, 1.0, 0.01);
        EXPECT_GE(f.halfExtent, 1.0);
        const double area = 4.0 * 0.4 * 0.3;
        std::vector<uint32_t> histogram(2 * mesh.leafCount, 0);
        double tolerance = 0;
        for (int face = 0; face < 6; ++face) {
            const std::vector<uint32_t> ids = faceIds(bake.get(), face);
            accumulate(ids, &histogram);
            const double c = glm::dot(n, kViews[face].axis);
            const bool frontFacesViewer = c > 0;
            const double expected = area * std::abs(c) / f.texelArea;
            const double edge = projectedPerimeterPixels(f, face, u, v) + 2.0;
            tolerance += edge;
            EXPECT_NEAR(double(countOf(ids, encodeId(leaf, frontFacesViewer))), expected, edge) << "face " << face;
            EXPECT_EQ(countOf(ids, encodeId(leaf, !frontFacesViewer)), 0u)
                << "face " << face << " shows the side facing away (front/back bit wrong)";
        }
        const std::vector<uint32_t> counts = readCounts(bake.get(), mesh.leafCount);
        EXPECT_EQ(counts, histogram) << "count pass differs from the histogram of the ID images";
        const double expectedSide = area * (std::abs(n.x) + std::abs(n.y) + std::abs(n.z)) / f.texelArea;
        EXPECT_NEAR(double(counts[0]), expectedSide, tolerance);
        EXPECT_NEAR(double(counts[1]), expectedSide, tolerance);
    }
}

TEST_F(BakeTest, StackedLeavesHideTheFarOneAndEdgeOnFacesSeeNothing) {
    TestMesh mesh;
    mesh.addFramingAnchors();
    const glm::dvec3 u(0.3, 0, 0), v(0, 0.3, 0);   // normal +Z
    const uint32_t nearLeaf = mesh.addQuad({0, 0, 0.5}, u, v);
    const uint32_t farLeaf = mesh.addQuad({0, 0, 0.0}, u, v);
    BakePtr bake = makeBake(context.get(), mesh, 64);
    ASSERT_NE(bake, nullptr);
    runBake(bake.get());
    const BakeFraming f = bakeFraming(bake.get());
    const double full = 0.36 / f.texelArea;
    const double edge = 4 * 0.6 / (2.0 * f.halfExtent / f.faceSize) + 2;
    const std::vector<uint32_t> counts = readCounts(bake.get(), mesh.leafCount);
    EXPECT_NEAR(double(counts[2 * (nearLeaf - 1)]), full, edge);   // front of the near leaf, seen from +Z
    EXPECT_EQ(counts[2 * (nearLeaf - 1) + 1], 0u);                   // its back is behind the far leaf from -Z
    EXPECT_EQ(counts[2 * (farLeaf - 1)], 0u);                        // far leaf's front: hidden exactly
    EXPECT_NEAR(double(counts[2 * (farLeaf - 1) + 1]), full, edge);
    // Both leaves are edge-on to the X and Y views: no pixel of theirs there.
    for (int face = 0; face < 4; ++face) {
        const std::vector<uint32_t> ids = faceIds(bake.get(), face);
        for (uint32_t id : ids) EXPECT_LT(id, 2u) << "face " << face << " shows an edge-on leaf";
    }
}

TEST_F(BakeTest, AlphaMaskedLeafKeepsAboutHalfAndTheRightQuadrants) {
    // 2x2 checkerboard: texels with (row < 32) == (col < 32) opaque.
    const uint32_t size = 64;
    std::vector<uint8_t> alpha(size * size);
    for (uint32_t y = 0; y < size; ++y)
        for (uint32_t x = 0; x < size; ++x) alpha[y * size + x] = ((y < 32) == (x < 32)) ? 255 : 0;
    AlphaMaskDesc masks;
    masks.alpha = alpha.data();
    masks.width = masks.height = size;
    masks.layers = 1;
    masks.cutoff = 0.5f;

    TestMesh mesh;
    mesh.addFramingAnchors();
    const glm::dvec3 c(0, 0, 0), u(0.5, 0, 0), v(0, 0.5, 0);
    const uint32_t leaf = mesh.addQuad(c, u, v, /*mask layer*/ 0);
    BakePtr bake = makeBake(context.get(), mesh, 64, 1, masks);
    ASSERT_NE(bake, nullptr);
    runBake(bake.get());
    const BakeFraming f = bakeFraming(bake.get());
    const double full = 1.0 / f.texelArea;
    const double pixelsPerSide = 1.0 / (2.0 * f.halfExtent / f.faceSize);
    const std::vector<uint32_t> counts = readCounts(bake.get(), mesh.leafCount);
    // Half the area, give or take the pixels along the outline and the two mask boundaries.
    const double tolerance = 6 * pixelsPerSide + 4;
    EXPECT_NEAR(double(counts[0]), 0.5 * full, tolerance);
    EXPECT_NEAR(double(counts[1]), 0.5 * full, tolerance);
    EXPECT_LT(double(counts[0]), 0.75 * full);

    const std::vector<uint32_t> ids = faceIds(bake.get(), 4);   // +Z: sees the front
    const auto idAt = [&](double s, double t) {                  // uv on the leaf -> id in the image
        const glm::dvec2 p = toPixel(f, 4, c + u * (2 * s - 1) + v * (2 * t - 1));
        return ids[size_t(p.y) * f.faceSize + size_t(p.x)];
    };
    EXPECT_EQ(idAt(0.25, 0.25), encodeId(leaf, true));
    EXPECT_EQ(idAt(0.75, 0.75), encodeId(leaf, true));
    EXPECT_EQ(idAt(0.75, 0.25), 0u);
    EXPECT_EQ(idAt(0.25, 0.75), 0u);
}

TEST_F(BakeTest, LeafInsideClosedTrunkIsNeverSeen) {
    TestMesh mesh;
    mesh.addFramingAnchors();
    mesh.addBox({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
    const uint32_t hidden = mesh.addQuad({0, 0, 0}, glm::dvec3(0.1, 0.05, 0), glm::dvec3(0, 0.05, 0.1));
    const uint32_t outside = mesh.addQuad({0.6, 0.6, 0.6}, glm::dvec3(0.1, 0, 0), glm::dvec3(0, 0.1, 0));
    BakePtr bake = makeBake(context.get(), mesh, 64);
    ASSERT_NE(bake, nullptr);
    runBake(bake.get());
    const std::vector<uint32_t> counts = readCounts(bake.get(), mesh.leafCount);
    EXPECT_EQ(counts[2 * (hidden - 1)], 0u);
    EXPECT_EQ(counts[2 * (hidden - 1) + 1], 0u);
    EXPECT_GT(counts[2 * (outside - 1)], 0u);
    EXPECT_GT(counts[2 * (outside - 1) + 1], 0u);
}

// ~120 random leaves around an occluder trunk: every pixel of every face against the ray caster.
TEST_F(BakeTest, RandomLeavesMatchRayCasterPixelByPixel) {
    TestMesh mesh;
    std::mt19937 rng(20080601);
    std::uniform_real_distribution<double> position(-1.0, 1.0), halfSize(0.05, 0.14);
    mesh.addBox({-0.2, -1.0, -0.2}, {0.2, 0.6, 0.2});
    for (int i = 0; i < 120; ++i) {
        glm::dvec3 u, v;
        basisFor(randomUnit(rng), &u, &v);
        mesh.addQuad({position(rng), position(rng), position(rng)}, u * halfSize(rng), v * halfSize(rng));
    }
    BakePtr bake = makeBake(context.get(), mesh, 64);
    ASSERT_NE(bake, nullptr);
    runBake(bake.get());
    const BakeFraming f = bakeFraming(bake.get());

    // Framing: the bounding cube of the set, with only a tiny margin.
    glm::dvec3 lo(1e30), hi(-1e30);
    for (size_t i = 0; i < mesh.positions.size(); i += 3) {
        const glm::dvec3 p(mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const glm::dvec3 half = 0.5 * (hi - lo);
    const double maxHalf = std::max({half.x, half.y, half.z});
    EXPECT_NEAR(glm::length(centreOf(f) - 0.5 * (lo + hi)), 0.0, 1e-5);
    EXPECT_GE(f.halfExtent, maxHalf);
    EXPECT_LE(f.halfExtent, maxHalf * 1.01);
    EXPECT_NEAR(f.texelArea, std::pow(2.0 * f.halfExtent / f.faceSize, 2.0), 1e-9);

    const std::vector<ref::Triangle> tris = mesh.triangles();
    const double texel = 2.0 * f.halfExtent / f.faceSize;
    const double edgeEpsilon = 0.02 * texel;        // rasteriser snapping + float transforms
    const double depthEpsilon = 1e-4 * f.halfExtent;
    const size_t sides = 2 * size_t(mesh.leafCount);
    std::vector<uint32_t> rayCounts(sides, 0), gpuHistogram(sides, 0), bound(sides, 0);
    size_t mismatches = 0, unexplained = 0, ambiguousPixels = 0, pixels = 0;
    for (int face = 0; face < 6; ++face) {
        const View& view = kViews[face];
        const auto project = [&](const glm::dvec3& p) { return p - view.axis * glm::dot(p, view.axis); };
        std::vector<ref::Triangle> flat = tris;   // the triangles as the view sees them
        std::vector<uint32_t> flatId(tris.size());
        for (size_t t = 0; t < tris.size(); ++t) {
            flat[t].a = project(tris[t].a);
            flat[t].b = project(tris[t].b);
            flat[t].c = project(tris[t].c);
            const bool front = glm::dot(glm::cross(tris[t].b - tris[t].a, tris[t].c - tris[t].a), view.axis) > 0;
            flatId[t] = encodeId(tris[t].leafId, front);
        }
        const std::vector<uint32_t> gpu = faceIds(bake.get(), face);
        accumulate(gpu, &gpuHistogram);
        for (uint32_t y = 0; y < f.faceSize; ++y) {
            for (uint32_t x = 0; x < f.faceSize; ++x) {
                ++pixels;
                const glm::dvec3 centre = pixelCentre(f, face, x, y);
                const std::vector<ref::Hit> hits = ref::allHits(centre + view.axis * (3.0 * f.halfExtent), -view.axis, tris);
                const uint32_t rayId = hits.empty() ? 0u : encodeId(hits[0].leafId, hits[0].frontFacing);
                if (rayId >= 2) ++rayCounts[rayId - 2];
                // Candidate ids a rasteriser may legitimately produce here, and whether it may differ.
                std::set<uint32_t> candidates{rayId};
                bool ambiguous = false;
                for (const ref::Hit& h : hits) candidates.insert(encodeId(h.leafId, h.frontFacing));
                if (hits.size() >= 2 && hits[1].t - hits[0].t < depthEpsilon &&
                    encodeId(hits[1].leafId, hits[1].frontFacing) != rayId)
                    ambiguous = true;
                const glm::dvec3 p = project(centre);
                for (size_t t = 0; t < flat.size(); ++t) {
                    if (ref::distanceToEdge(p, flat[t]) < edgeEpsilon) {
                        candidates.insert(flatId[t]);
                        ambiguous = true;
                    }
                }
                if (ambiguous) {
                    candidates.insert(0u);   // at a silhouette the background (or an occluder) may win
                    ++ambiguousPixels;
                    for (uint32_t id : candidates)
                        if (id >= 2) ++bound[id - 2];
                }
                const uint32_t gpuId = gpu[size_t(y) * f.faceSize + x];
                if (gpuId != rayId) {
                    ++mismatches;
                    if (!ambiguous || !candidates.count(gpuId)) {
                        if (++unexplained <= 5) {
                            std::string detail;
                            for (const ref::Hit& h : hits)
                                detail += " [t " + std::to_string(h.t) + " id " + std::to_string(encodeId(h.leafId, h.frontFacing)) +
                                          "]";
                            ADD_FAILURE() << "face " << face << " pixel (" << x << ", " << y << "): GPU id " << gpuId
                                          << ", ray id " << rayId << " (not explained by a nearby edge or depth tie); hits" << detail;
                        }
                    }
                }
            }
        }
    }
    const std::vector<uint32_t> counts = readCounts(bake.get(), mesh.leafCount);
    EXPECT_EQ(counts, gpuHistogram) << "count pass differs from the histogram of the ID images";
    uint32_t maxDiff = 0, sidesDiffering = 0;
    for (size_t k = 0; k < sides; ++k) {
        const uint32_t diff = counts[k] > rayCounts[k] ? counts[k] - rayCounts[k] : rayCounts[k] - counts[k];
        maxDiff = std::max(maxDiff, diff);
        if (diff) ++sidesDiffering;
        EXPECT_LE(diff, bound[k]) << "leaf " << k / 2 + 1 << (k % 2 ? " back" : " front") << ": GPU " << counts[k]
                                  << ", ray " << rayCounts[k];
    }
    EXPECT_EQ(unexplained, 0u);
    size_t totalVisible = 0;
    for (uint32_t c : rayCounts) totalVisible += c;
    EXPECT_GT(totalVisible, pixels / 20) << "scene too sparse to test anything";
    std::printf("bake vs ray caster (N=64, %u leaves): %zu pixels, %zu leaf pixels, %zu mismatching (%zu near edges), "
                "%u of %zu leaf sides differ, max |GPU - ray| = %u\n",
                mesh.leafCount, pixels, totalVisible, mismatches, ambiguousPixels, sidesDiffering, sides, maxDiff);
}

TEST_F(BakeTest, RecordingTwiceGivesTheSameCountsAndTimingsAreReadable) {
    TestMesh mesh;
    mesh.addFramingAnchors();
    mesh.addQuad({0, 0, 0}, {0.4, 0.1, 0}, {0, 0.2, 0.3});
    BakePtr bake = makeBake(context.get(), mesh, 32);
    ASSERT_NE(bake, nullptr);
    uint32_t counts[2];
    EXPECT_EQ(readBakeCounts(bake.get(), counts, 2), Result::NotReady);
    double rasterNs = -1, countNs = -1, copyNs = -1;
    EXPECT_EQ(readBakeTimings(bake.get(), &rasterNs, &countNs), Result::NotReady);
    EXPECT_EQ(readBakeIdCopyTiming(bake.get(), &copyNs), Result::NotReady);
    runBake(bake.get());
    const std::vector<uint32_t> first = readCounts(bake.get(), 1);
    EXPECT_GT(first[0], 0u);
    // Second bake + the timed copy in one command buffer (sync validation checks the reuse).
    Result a = Result::VulkanError, b = Result::VulkanError;
    ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) {
        a = recordBake(bake.get(), cmd);
        b = recordBakeIdCopy(bake.get(), cmd);
    }),
              VK_SUCCESS);
    EXPECT_EQ(a, Result::Success);
    EXPECT_EQ(b, Result::Success);
    EXPECT_EQ(readCounts(bake.get(), 1), first);
    ASSERT_EQ(readBakeTimings(bake.get(), &rasterNs, &countNs), Result::Success);
    ASSERT_EQ(readBakeIdCopyTiming(bake.get(), &copyNs), Result::Success);
    EXPECT_GE(rasterNs, 0.0);
    EXPECT_GE(countNs, 0.0);
    EXPECT_GE(copyNs, 0.0);
    EXPECT_TRUE(std::isfinite(rasterNs) && std::isfinite(countNs) && std::isfinite(copyNs));
    EXPECT_EQ(readBakeCounts(bake.get(), counts, 3), Result::InvalidArgument);
}

TEST_F(BakeTest, QueriedMemoryEqualsAllocatedMemory) {
    TestMesh mesh;
    mesh.addFramingAnchors();
    for (int i = 0; i < 10; ++i) mesh.addQuad({0.1 * i - 0.5, 0, 0}, {0.05, 0, 0}, {0, 0.05, 0});
    const BakeDesc desc{.geometry = mesh.desc(), .resolution = 96, .supersample = 2};
    MemoryReport queried;
    ASSERT_EQ(queryBakeMemory(context.get(), desc, &queried), Result::Success);
    const BakePtr bake = test::makeBake(context.get(), desc);
    ASSERT_TRUE(bake);
    MemoryReport allocated;
    ASSERT_EQ(bakeAllocatedMemory(bake.get(), &allocated), Result::Success);
    ASSERT_EQ(queried.count, allocated.count);
    EXPECT_EQ(queried.totalBytes, allocated.totalBytes);
    std::map<std::string, VkDeviceSize> byName;
    VkDeviceSize sum = 0;
    for (uint32_t i = 0; i < queried.count; ++i) {
        byName[queried.entries[i].name] = queried.entries[i].bytes;
        sum += queried.entries[i].bytes;
    }
    EXPECT_EQ(sum, queried.totalBytes);
    for (uint32_t i = 0; i < allocated.count; ++i)
        EXPECT_EQ(byName[allocated.entries[i].name], allocated.entries[i].bytes) << allocated.entries[i].name;
    const VkDeviceSize face = 192ull * 192ull;
    EXPECT_GE(byName["bake.id_cube"], 6 * face * 4);
    EXPECT_LE(byName["bake.id_cube"], 2 * 6 * face * 4);
    EXPECT_GE(byName["bake.depth"], face * 4);
    EXPECT_GE(byName["bake.counts"], (2ull * 10 + 2) * 4);
    EXPECT_GE(byName["bake.vertices"], mesh.leafIds.size() * 32ull);
}

TEST_F(BakeTest, RefusesOutOfRangeResolutionAndNamesTheField) {
    TestMesh mesh;
    mesh.addQuad({0, 0, 0}, {0.4, 0, 0}, {0, 0.4, 0});
    struct Case {
        uint32_t resolution, supersample;
        const char* field;
    };
    for (const Case& c : {Case{8, 1, "resolution"}, Case{15, 1, "resolution"}, Case{5000, 1, "resolution"},
                          Case{64, 0, "supersample"}, Case{4096, 3, "supersample"}}) {
        SCOPED_TRACE(std::to_string(c.resolution) + " x " + std::to_string(c.supersample));
        BakeDesc desc;
        desc.geometry = mesh.desc();
        desc.resolution = c.resolution;
        desc.supersample = c.supersample;
        test::clearCanopyMessages();
        Bake* bake = nullptr;
        EXPECT_EQ(createBake(context.get(), desc, &bake), Result::InvalidArgument);
        EXPECT_EQ(bake, nullptr);
        MemoryReport report;
        EXPECT_EQ(queryBakeMemory(context.get(), desc, &report), Result::InvalidArgument);
        EXPECT_TRUE(test::canopyMessageContains(c.field)) << "no message names " << c.field;
    }
}

// Measurement, not a check: CANOPY_BAKE_BENCH=1 (preferably CANOPY_VALIDATION=0) prints the GPU
// time of the raster and count passes and the ID-copy floor for the default procedural tree.
TEST_F(BakeTest, BenchmarkProceduralTree) {
    if (test::env("CANOPY_BAKE_BENCH", "0") != "1") GTEST_SKIP() << "set CANOPY_BAKE_BENCH=1 to measure";
    const scene::Scene tree = scene::makeProceduralTree();
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(tree, /*includeOccluders*/ true);
    for (uint32_t n : {256u, 1024u}) {
        BakeDesc desc;
        desc.geometry = geometry.geometry();
        desc.masks = geometry.masks();
        desc.resolution = n;
        Bake* raw = nullptr;
        ASSERT_EQ(createBake(context.get(), desc, &raw), Result::Success);
        BakePtr bake(raw);
        double best[3] = {1e30, 1e30, 1e30};
        for (int rep = 0; rep < 3; ++rep) {
            ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) {
                recordBake(bake.get(), cmd);
                recordBakeIdCopy(bake.get(), cmd);
            }),
                      VK_SUCCESS);
            double raster = 0, count = 0, copy = 0;
            ASSERT_EQ(readBakeTimings(bake.get(), &raster, &count), Result::Success);
            ASSERT_EQ(readBakeIdCopyTiming(bake.get(), &copy), Result::Success);
            best[0] = std::min(best[0], raster);
            best[1] = std::min(best[1], count);
            best[2] = std::min(best[2], copy);
        }
        std::vector<uint32_t> counts(2 * size_t(geometry.leafCount));
        ASSERT_EQ(readBakeCounts(bake.get(), counts.data(), counts.size()), Result::Success);
        size_t seen = 0;
        for (size_t l = 0; l < geometry.leafCount; ++l) seen += (counts[2 * l] + counts[2 * l + 1]) > 0;
        std::printf("bake bench N=%u: %u leaves (%zu seen), %u indices: raster %.3f ms, count %.3f ms, id copy %.3f ms, "
                    "bake_count_vs_copy %.2f\n",
                    n, geometry.leafCount, seen, desc.geometry.indexCount, best[0] * 1e-6, best[1] * 1e-6, best[2] * 1e-6,
                    best[2] > 0 ? best[1] / best[2] : 0.0);
    }
}
