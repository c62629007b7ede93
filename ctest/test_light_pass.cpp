// The light-space pass against the independent CPU ray caster (ctest/reference/ray_cast.h): for
// every texel centre a ray along the light (built from the matrix lightMapInfo returns, inverted
// here in double) gives the nearest and farthest leaf depth and the (opacity-weighted) number of
// leaves; the decoded map must match. Plus the fit, texel snapping, resize, the state contract and
// refusals. CANOPY_LIGHT_BENCH=1 adds the 4000 / 40000 leaf timing at 1024^2.
#include <canopy/canopy.h>

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <random>
#include <type_traits>
#include <vector>

#include "gpu_helpers.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "ray_cast.h"
#include "test_host.h"

using namespace canopy;

namespace {

struct Foliage : test::LeafMesh {
    void translate(glm::vec3 t) {
        for (size_t i = 0; i < positions.size(); i += 3)
            for (int k = 0; k < 3; ++k) positions[i + k] += t[k];
    }
};

// `count` randomly placed and oriented square leaves (two triangles each) in [-1, 1]^3.
Foliage randomLeaves(uint32_t count, uint32_t seed, bool mixedTransparency, float halfSizeMin = 0.05f,
                     float halfSizeMax = 0.15f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(-1.f, 1.f), size(halfSizeMin, halfSizeMax), alpha(0.f, 0.9f);
    Foliage f;
    f.leafCount = count;
    for (uint32_t leaf = 0; leaf < count; ++leaf) {
        const glm::vec3 centre(unit(rng), unit(rng), unit(rng));
        const test::LeafFrame<glm::vec3> frame = test::randomLeafFrame<glm::vec3>(rng, unit);
        const glm::vec3 u = frame.u, v = frame.v;
        const float s = size(rng);
        const uint32_t base = uint32_t(f.leafIds.size());
        const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (const auto& c : corners) {
            const glm::vec3 p = centre + s * (c[0] * u + c[1] * v);
            f.positions.insert(f.positions.end(), {p.x, p.y, p.z});
            f.texcoords.insert(f.texcoords.end(), {0.5f + 0.4f * c[0], 0.5f + 0.4f * c[1]});
            f.leafIds.push_back(leaf + 1);
        }
        f.indices.insert(f.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        if (mixedTransparency) f.transparency.push_back(leaf % 5 == 0 ? 0.f : alpha(rng));
    }
    return f;
}

using test::SingleTreePassPtr;

SingleTreePassPtr makePass(Context* context, const Foliage& foliage, uint32_t width, uint32_t height,
                      const AlphaMaskDesc& masks = {}, LightMapInit init = LightMapInit::Auto,
                      LightMapFit fit = LightMapFit::Bounds, LightMapEncoding encoding = LightMapEncoding::Rgba32f) {
    return test::makeLightPass(context, {.geometry = foliage.desc(), .masks = masks, .width = width, .height = height,
                                         .init = init, .fit = fit, .encoding = encoding});
}

using test::kTransferConsumer;
const ImageState kShaderConsumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                 VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
using test::renderMap;
using test::matrixOf;

// Optional alpha mask on the leaves: the reference keeps a hit when the mask at its texcoord passes.
struct MaskRef {
    bool enabled = false;
    // Kept where u >= 0.5 (the test mask is 0 left of u = 0.5, 1 right of it); ambiguous within `band`.
    double band = 0.03;
};

// Texel centres this close to a triangle edge may go either way. The rasteriser snaps vertices to
// its sub-pixel grid (lavapipe: subPixelPrecisionBits = 8, 1/256 texel), which moves edges by up
// to that much; 1e-4 texel (float rounding alone) is not enough on such a device.
double edgeExclusionTexels() {
    const uint32_t bits = test::testHost()->properties().limits.subPixelPrecisionBits;
    return std::max(1e-4, std::ldexp(1.0, -int(bits)));
}
struct CompareStats {
    uint32_t compared = 0, excludedNearEdge = 0, nonEmpty = 0;
};

// What an encoding adds to the comparison with the ray reference (LightMapEncoding, canopy.h):
//   depth: RGBA16F converts to half floats (one step, 2^-10 relative: lavapipe truncates rather than
//   rounds), UNORM to 1/65535 (half a step);
//   count: RGBA16F sums half floats (each add within one step, 2^-10 of the sum), UNORM rounds each weight to
//   1/257 of a leaf, both exact for whole weights; Rg32fStencil counts fragments: N exactly, W = N x
//   countScale.
struct EncodingTolerance {
    double depthRelative = 0.0, depthAbsolute = 0.0;  // added to the float-interpolation tolerance
    double countPerLeaf = 0.0;                        // |W - exact| <= countPerLeaf x (leaves + 1) (+ relative for 16F)
    bool halfSum = false;
};
EncodingTolerance toleranceOf(LightMapEncoding encoding) {
    EncodingTolerance t;
    if (encoding == LightMapEncoding::Rgba16f) {
        t.depthRelative = std::ldexp(1.0, -10);  // one step of the 10-bit mantissa
        t.depthAbsolute = std::ldexp(1.0, -25);
        t.halfSum = true;
    } else if (encoding == LightMapEncoding::Rgba16Unorm) {
        t.depthAbsolute = 0.5 / 65535.0;
        t.countPerLeaf = 0.5 / 257.0;
    } else if (encoding == LightMapEncoding::Rg16UnormStencil) {
        t.depthAbsolute = 0.5 / 65535.0;
    }
    return t;
}

// Compares the decoded map with the ray reference at every texel centre.
CompareStats compareWithReference(const Foliage& foliage, const LightMapInfo& info, const std::vector<float>& texels,
                                  const MaskRef& mask = {}) {
    const std::vector<reference::Triangle> tris =
        reference::trianglesFrom(foliage.positions, foliage.indices, foliage.leafIds);
    const glm::dmat4 m = matrixOf(info);
    const glm::dmat4 inv = glm::inverse(m);
    const uint32_t W = info.extent.width, H = info.extent.height;

    // Triangles in texel coordinates, for the "centre on an edge" exclusion.
    struct Tri2 {
        glm::dvec2 p[3];
        double depthSlope;  // |dz/dx| + |dz/dy| per texel (light depth across the triangle)
    };
    std::vector<Tri2> tris2(tris.size());
    auto toTexel = [&](const glm::dvec3& w) {
        const glm::dvec4 c = m * glm::dvec4(w, 1.0);
        return glm::dvec3((c.x + 1.0) * 0.5 * W, (c.y + 1.0) * 0.5 * H, c.z);
    };
    for (size_t t = 0; t < tris.size(); ++t) {
        const glm::dvec3 a = toTexel(tris[t].a), b = toTexel(tris[t].b), c = toTexel(tris[t].c);
        const glm::dvec2 e1 = glm::dvec2(b) - glm::dvec2(a), e2 = glm::dvec2(c) - glm::dvec2(a);
        const double det = e1.x * e2.y - e1.y * e2.x;
        double slope = 0.0;
        if (det != 0.0) {
            const double dzdx = ((b.z - a.z) * e2.y - (c.z - a.z) * e1.y) / det;
            const double dzdy = ((c.z - a.z) * e1.x - (b.z - a.z) * e2.x) / det;
            slope = std::abs(dzdx) + std::abs(dzdy);
        }
        tris2[t] = {{glm::dvec2(a), glm::dvec2(b), glm::dvec2(c)}, slope};
    }

    const glm::dvec3 direction = glm::dvec3(inv * glm::dvec4(0, 0, 1, 0));  // one unit of light z
    const double kEdgeExclusionTexels = edgeExclusionTexels();
    const EncodingTolerance encoded = toleranceOf(info.encoding);
    const bool stencil = info.countImage != VK_NULL_HANDLE;
    const std::vector<uint8_t> stencilCounts = stencil ? test::readLightMapStencil(*test::testHost(), info) : std::vector<uint8_t>{};
    CompareStats stats;
    for (uint32_t y = 0; y < H; ++y) {
        for (uint32_t x = 0; x < W; ++x) {
            const glm::dvec2 centre(x + 0.5, y + 0.5);
            bool nearEdge = std::any_of(tris2.begin(), tris2.end(),
                                        [&](const Tri2& t) { return test::nearTriangleEdge(centre, t.p, kEdgeExclusionTexels); });
            const double cx = -1.0 + (2.0 * x + 1.0) / W, cy = -1.0 + (2.0 * y + 1.0) / H;
            const glm::dvec3 origin = glm::dvec3(inv * glm::dvec4(cx, cy, -0.5, 1.0));
            std::vector<reference::Hit> hits = reference::allHits(origin, direction, tris);
            if (mask.enabled) {
                bool ambiguous = false;
                std::vector<reference::Hit> kept;
                for (const reference::Hit& hit : hits) {
                    // Texcoord of the hit from the barycentrics of the triangle's vertices.
                    const uint32_t* idx = &foliage.indices[3 * hit.triangle];
                    const double u = (1 - hit.u - hit.v) * foliage.texcoords[2 * idx[0]] +
                                     hit.u * foliage.texcoords[2 * idx[1]] + hit.v * foliage.texcoords[2 * idx[2]];
                    if (std::abs(u - 0.5) < mask.band) ambiguous = true;
                    if (u >= 0.5) kept.push_back(hit);
                }
                hits = kept;
                nearEdge = nearEdge || ambiguous;
            }
            if (nearEdge) {
                ++stats.excludedNearEdge;
                continue;
            }
            ++stats.compared;
            const float* t = &texels[4 * (size_t(y) * W + x)];
            if (hits.empty()) {
                EXPECT_TRUE(t[0] == 1.f && t[1] == 1.f && t[3] == 0.f)
                    << "texel " << x << "," << y << " should be empty: " << t[0] << " " << t[1] << " " << t[3];
                continue;
            }
            ++stats.nonEmpty;
            // Depth tolerance: float interpolation (1e-5) plus what snapping the vertices to the
            // rasteriser's sub-pixel grid (<= 2^-bits texel per axis) moves the depth plane at the
            // centre, which grows with the triangle's depth slope (steep leaves).
            double zNear = 2, zFar = -2, weight = 0, nearTolerance = 0, farTolerance = 0;
            for (const reference::Hit& hit : hits) {
                const double z = -0.5 + hit.t;
                const double tolerance = 1e-5 + 2.0 * kEdgeExclusionTexels * tris2[hit.triangle].depthSlope;
                if (z < zNear) zNear = z, nearTolerance = tolerance;
                if (z > zFar) zFar = z, farTolerance = tolerance;
                weight += foliage.transparency.empty() ? 1.0 : 1.0 - double(foliage.transparency[hit.leafId - 1]);
            }
            nearTolerance += encoded.depthAbsolute + encoded.depthRelative * zNear;
            farTolerance += encoded.depthAbsolute + encoded.depthRelative * (1.0 - zFar);
            EXPECT_NEAR(t[0], zNear, nearTolerance) << "Zn at texel " << x << "," << y;
            EXPECT_NEAR(1.0 - double(t[1]), zFar, farTolerance) << "Zf at texel " << x << "," << y;
            EXPECT_EQ(t[2], 1.f) << "B is never written (stays at its clear value 1) at texel " << x << "," << y;
            const double n = double(hits.size());
            if (stencil)
                EXPECT_EQ(double(stencilCounts[size_t(y) * W + x]), std::min(n, 255.0)) << "stencil count at texel " << x << "," << y;
            else if (foliage.transparency.empty())
                EXPECT_EQ(double(t[3]), n) << "count at texel " << x << "," << y;
            else
                EXPECT_NEAR(t[3], weight,
                            1e-6 * n + 1e-6 + encoded.countPerLeaf * (n + 1) + (encoded.halfSum ? std::ldexp(n + 1, -10) * weight : 0.0))
                    << "weighted count at texel " << x << "," << y;
        }
    }
    // Few centres lie that close to an edge: bound them (1% of the texels; the mask band adds more).
    EXPECT_LE(stats.excludedNearEdge, mask.enabled ? W * H / 10 : W * H / 100 + 2);
    EXPECT_GT(stats.nonEmpty, W * H / 20) << "the foliage should cover a good part of the fitted map";
    return stats;
}

// The box of the foliage's vertices after `m` (by default none: world space).
struct Bounds {
    glm::dvec3 lo = glm::dvec3(1e30), hi = glm::dvec3(-1e30);
};
Bounds vertexBounds(const Foliage& foliage, const glm::dmat4& m = glm::dmat4(1.0)) {
    Bounds b;
    for (size_t i = 0; i < foliage.positions.size(); i += 3) {
        const glm::dvec3 p(foliage.positions[i], foliage.positions[i + 1], foliage.positions[i + 2]);
        const glm::dvec3 q = glm::dvec3(m * glm::dvec4(p, 1.0));
        b.lo = glm::min(b.lo, q);
        b.hi = glm::max(b.hi, q);
    }
    return b;
}

// The 8 corners of the foliage's box in light clip space: inside [-1,1]^2 x [0,1] and tight.
void expectTightFit(const Foliage& foliage, const LightMapInfo& info) {
    const Bounds world = vertexBounds(foliage);
    const glm::dvec3 lo = world.lo, hi = world.hi;
    const glm::dmat4 m = matrixOf(info);
    glm::dvec3 clo(1e30), chi(-1e30);
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
        const glm::dvec3 q = glm::dvec3(m * glm::dvec4(p, 1.0));
        clo = glm::min(clo, q);
        chi = glm::max(chi, q);
    }
    const double W = info.extent.width, H = info.extent.height;
    EXPECT_GE(clo.x, -1.0 + 1.0 / W);  // at least ~one texel of margin
    EXPECT_LE(chi.x, 1.0 - 1.0 / W);
    EXPECT_GE(clo.y, -1.0 + 1.0 / H);
    EXPECT_LE(chi.y, 1.0 - 1.0 / H);
    // Tight: the box spans the map but for the margins and the texel-size quantisation (1/128).
    EXPECT_GE((chi.x - clo.x) * 0.5 * W, (W - 4.0) / (1.0 + 1.0 / 64.0));
    EXPECT_GE((chi.y - clo.y) * 0.5 * H, (H - 4.0) / (1.0 + 1.0 / 64.0));
    EXPECT_GT(clo.z, 0.0);
    EXPECT_LT(clo.z, 1e-3);
    EXPECT_LT(chi.z, 1.0);
    EXPECT_GT(chi.z, 1.0 - 1e-3);
}

// LightMapFit::Foliage: the VERTICES in light clip space lie inside [-1,1]^2 x [0,1] with a texel of
// margin, and span the map but for the margins, the texel-size quantisation and the outline's slack
// (one grid cell of the bounds, 1/64, across y and z on each side).
void expectFoliageFit(const Foliage& foliage, const LightMapInfo& info) {
    const Bounds world = vertexBounds(foliage);
    const glm::dvec3 cell = (world.hi - world.lo) / 64.0;
    const glm::dmat4 m = matrixOf(info);
    const Bounds clip = vertexBounds(foliage, m);
    const glm::dvec3 clo = clip.lo, chi = clip.hi;
    const double W = info.extent.width, H = info.extent.height;
    EXPECT_GE(clo.x, -1.0 + 1.0 / W);
    EXPECT_LE(chi.x, 1.0 - 1.0 / W);
    EXPECT_GE(clo.y, -1.0 + 1.0 / H);
    EXPECT_LE(chi.y, 1.0 - 1.0 / H);
    EXPECT_GT(clo.z, 0.0);
    EXPECT_LT(chi.z, 1.0);
    // The outline's slack along each light axis, in that axis's clip units: 2 (cell_y |u_y| + cell_z |u_z|).
    auto slack = [&](int row) {
        const glm::dvec3 r(m[0][row], m[1][row], m[2][row]);  // world -> clip along this axis
        return 2.0 * (cell.y * std::abs(r.y) + cell.z * std::abs(r.z));
    };
    EXPECT_GE((chi.x - clo.x + slack(0)) * 0.5 * W, (W - 4.0) / (1.0 + 1.0 / 64.0));
    EXPECT_GE((chi.y - clo.y + slack(1)) * 0.5 * H, (H - 4.0) / (1.0 + 1.0 / 64.0));
    EXPECT_LT(clo.z, 1e-3 + slack(2));
    EXPECT_GT(chi.z, 1.0 - 1e-3 - slack(2));
}

// World size of one texel along the light's x axis.
double texelWorldSize(const LightMapInfo& info) {
    const glm::dmat4 m = matrixOf(info);
    return 2.0 / (double(info.extent.width) * glm::length(glm::dvec3(m[0][0], m[1][0], m[2][0])));
}

const glm::vec3 kDirections[] = {
    {0.f, -1.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 0.f, -1.f}, {0.3f, -0.8f, 0.5f}, {-0.6f, -0.3f, 0.74f}, {0.05f, 0.99f, -0.1f},
};

void setDirection(SingleTreeLightPass* pass, glm::vec3 d) {
    DirectionalLight light;
    light.direction[0] = d.x, light.direction[1] = d.y, light.direction[2] = d.z;
    ASSERT_EQ(setLight(pass, light), Result::Success);
}

// The pass's map, lit from each of `directions` in turn, against the ray reference.
void compareAtDirections(SingleTreeLightPass* pass, const Foliage& foliage, std::initializer_list<glm::vec3> directions) {
    for (glm::vec3 d : directions) {
        setDirection(pass, d);
        compareWithReference(foliage, lightMapInfo(pass), renderMap(pass));
    }
}

}  // namespace

// The suite's fixture lives in a namespace of its own: at global scope its name would clash with
// canopy::LightPass (using namespace canopy) and the test names (LightPass.*) stay as they were.
namespace light_pass_suite {

// Every test here needs the device and a context (test::ContextTest makes both or skips).
class LightPass : public test::ContextTest {};

TEST_F(LightPass, OpaqueLeavesMatchRayReference) {
    const Foliage foliage = randomLeaves(100, 7, false);
    SingleTreePassPtr pass = makePass(context.get(), foliage, 64, 64);
    ASSERT_TRUE(pass);
    for (glm::vec3 d : kDirections) {
        SCOPED_TRACE(testing::Message() << "direction " << d.x << "," << d.y << "," << d.z);
        setDirection(pass.get(), d);
        const std::vector<float> texels = renderMap(pass.get());
        const LightMapInfo info = lightMapInfo(pass.get());
        const glm::vec3 unit = glm::normalize(d);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(info.lightDirection[k], unit[k], 1e-6);
        expectTightFit(foliage, info);
        const CompareStats s = compareWithReference(foliage, info, texels);
        std::printf("direction (%g, %g, %g): %u texels compared, %u non-empty, %u excluded near an edge\n", d.x, d.y, d.z,
                    s.compared, s.nonEmpty, s.excludedNearEdge);
    }
}

// Both ways of starting the map empty (load-op clear, full-map draw) give the reference map; the
// pass renders several directions into the same image, so a texel left uninitialised would keep a
// value of the previous direction (or of fresh memory) and fail the empty-texel check.
TEST_F(LightPass, BothInitialisationsMatchRayReference) {
    const Foliage foliage = randomLeaves(100, 13, true);
    for (LightMapInit init : {LightMapInit::LoadOpClear, LightMapInit::Draw, LightMapInit::Auto}) {
        SCOPED_TRACE(testing::Message() << "LightMapInit " << uint32_t(init));
        SingleTreePassPtr pass = makePass(context.get(), foliage, 96, 64, {}, init);
        ASSERT_TRUE(pass);
        const bool cpuDevice = test::testHost()->properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
        const bool expectDraw = init == LightMapInit::Draw || (init == LightMapInit::Auto && cpuDevice);
        EXPECT_EQ(lightPassFeatures(pass.get()).initByDraw, expectDraw);
        compareAtDirections(pass.get(), foliage, {kDirections[1], kDirections[4], kDirections[0]});
    }
}

TEST_F(LightPass, MixedTransparencyWeightsTheCount) {
    const Foliage foliage = randomLeaves(120, 11, true);
    SingleTreePassPtr pass = makePass(context.get(), foliage, 128, 128);
    ASSERT_TRUE(pass);
    compareAtDirections(pass.get(), foliage, {kDirections[0], kDirections[3]});
}

TEST_F(LightPass, AlphaMaskedTexelsAreDiscarded) {
    Foliage foliage = randomLeaves(60, 23, false, 0.12f, 0.25f);
    foliage.maskLayers.assign(foliage.leafIds.size(), 0u);
    // 16x1 mask, one layer: 0 for u < 0.5, 255 from there (texcoords stay in [0.1, 0.9], away from the wrap).
    std::vector<uint8_t> alpha(16);
    for (int i = 0; i < 16; ++i) alpha[i] = i < 8 ? 0 : 255;
    AlphaMaskDesc masks;
    masks.alpha = alpha.data();
    masks.width = 16;
    masks.height = 1;
    masks.layers = 1;
    masks.cutoff = 0.5f;
    SingleTreePassPtr pass = makePass(context.get(), foliage, 64, 64, masks);
    ASSERT_TRUE(pass);
    setDirection(pass.get(), kDirections[4]);
    MaskRef maskRef;
    maskRef.enabled = true;
    compareWithReference(foliage, lightMapInfo(pass.get()), renderMap(pass.get()), maskRef);
}

TEST_F(LightPass, ResizeRefitsAndStaysCorrect) {
    const Foliage foliage = randomLeaves(80, 5, false);
    SingleTreePassPtr pass = makePass(context.get(), foliage, 64, 64);
    ASSERT_TRUE(pass);
    setDirection(pass.get(), kDirections[3]);
    renderMap(pass.get());
    const LightMapInfo before = lightMapInfo(pass.get());
    ASSERT_EQ(resizeLightMap(pass.get(), 48, 80), Result::Success);
    const LightMapInfo after = lightMapInfo(pass.get());
    EXPECT_EQ(after.extent.width, 48u);
    EXPECT_EQ(after.extent.height, 80u);
    EXPECT_EQ(after.layout, VK_IMAGE_LAYOUT_UNDEFINED);
    EXPECT_NE(std::memcmp(before.worldToLight, after.worldToLight, sizeof after.worldToLight), 0);
    const std::vector<float> texels = renderMap(pass.get());
    expectTightFit(foliage, lightMapInfo(pass.get()));
    compareWithReference(foliage, lightMapInfo(pass.get()), texels);
}

// LightMapFit::Foliage fits the map to the leaves, not to their box: tight around the vertices, finer
// texels than the Bounds fit for a round crown, and the map still matches the ray reference.
TEST_F(LightPass, FoliageFitIsTightAndMatchesRayReference) {
    // Leaves inside a ball: its box's corners project ~1.4-1.7x wider than the ball along most directions.
    Foliage foliage = randomLeaves(150, 31, true);
    for (size_t i = 0; i < foliage.positions.size(); i += 3) {
        glm::vec3 p(foliage.positions[i], foliage.positions[i + 1], foliage.positions[i + 2]);
        const float r = glm::length(p);
        if (r > 1.f) p /= r;
        for (int k = 0; k < 3; ++k) foliage.positions[i + k] = p[k];
    }
    SingleTreePassPtr tight = makePass(context.get(), foliage, 96, 80, {}, LightMapInit::Auto, LightMapFit::Foliage);
    SingleTreePassPtr bounds = makePass(context.get(), foliage, 96, 80, {}, LightMapInit::Auto, LightMapFit::Bounds);
    ASSERT_TRUE(tight && bounds);
    for (glm::vec3 d : kDirections) {
        SCOPED_TRACE(testing::Message() << "direction " << d.x << "," << d.y << "," << d.z);
        setDirection(tight.get(), d);
        setDirection(bounds.get(), d);
        const std::vector<float> texels = renderMap(tight.get());
        const LightMapInfo info = lightMapInfo(tight.get());
        expectFoliageFit(foliage, info);
        const double ratio = texelWorldSize(info) / texelWorldSize(lightMapInfo(bounds.get()));
        std::printf("direction (%g, %g, %g): Foliage / Bounds texel size %.3f\n", d.x, d.y, d.z, ratio);
        // Never coarser; along an axis the box and the ball project alike, an oblique light sees the
        // box corners spread (kDirections[3] and [4]).
        EXPECT_LE(ratio, 1.0);
        if (d == kDirections[3] || d == kDirections[4]) {
            EXPECT_LT(ratio, 0.8);
        }
        compareWithReference(foliage, info, texels);
    }
}

// The texel grid depends on the light direction and the foliage only.
TEST_F(LightPass, SnappingKeepsTheTexelGrid) {
    const uint32_t W = 64, H = 64;
    const Foliage original = randomLeaves(50, 3, false);
    for (LightMapFit fit : {LightMapFit::Bounds, LightMapFit::Foliage})
    for (glm::vec3 d : kDirections) {
        SCOPED_TRACE(testing::Message() << "fit " << uint32_t(fit) << " direction " << d.x << "," << d.y << "," << d.z);
        SingleTreePassPtr reference = makePass(context.get(), original, W, H, {}, LightMapInit::Auto, fit);
        ASSERT_TRUE(reference);
        setDirection(reference.get(), d);
        const LightMapInfo first = lightMapInfo(reference.get());
        // Re-calling setLight with the same direction gives the identical matrix (and a render in
        // between changes nothing).
        setDirection(reference.get(), d);
        EXPECT_EQ(std::memcmp(first.worldToLight, lightMapInfo(reference.get()).worldToLight, 64), 0);
        renderMap(reference.get());
        setDirection(reference.get(), d);
        EXPECT_EQ(std::memcmp(first.worldToLight, lightMapInfo(reference.get()).worldToLight, 64), 0);

        // Translated copies: sub-texel and multi-texel moves, and a move along the light.
        const glm::vec3 moves[] = {{0.013f, -0.007f, 0.021f}, {0.002f, 0.f, 0.f}, {0.5f, -0.25f, 0.75f},
                                   glm::normalize(d) * 0.3f};
        for (glm::vec3 t : moves) {
            Foliage moved = original;
            moved.translate(t);
            SingleTreePassPtr pass = makePass(context.get(), moved, W, H, {}, LightMapInit::Auto, fit);
            ASSERT_TRUE(pass);
            setDirection(pass.get(), d);
            const LightMapInfo info = lightMapInfo(pass.get());
            // Same basis and texel size: the x and y rows' linear parts are bit-identical.
            for (int c = 0; c < 3; ++c) {
                EXPECT_EQ(info.worldToLight[4 * c + 0], first.worldToLight[4 * c + 0]) << "x row, column " << c;
                EXPECT_EQ(info.worldToLight[4 * c + 1], first.worldToLight[4 * c + 1]) << "y row, column " << c;
            }
            // The window origin moved by whole texels only.
            const double shiftX = (double(info.worldToLight[12]) - double(first.worldToLight[12])) * 0.5 * W;
            const double shiftY = (double(info.worldToLight[13]) - double(first.worldToLight[13])) * 0.5 * H;
            EXPECT_NEAR(shiftX, std::round(shiftX), 1e-3) << "move " << t.x << "," << t.y << "," << t.z;
            EXPECT_NEAR(shiftY, std::round(shiftY), 1e-3) << "move " << t.x << "," << t.y << "," << t.z;
        }
    }
}

TEST_F(LightPass, StateContractAndTiming) {
    const Foliage foliage = randomLeaves(40, 9, true);
    SingleTreePassPtr pass = makePass(context.get(), foliage, 32, 32);
    ASSERT_TRUE(pass);
    double ns = 0;
    EXPECT_EQ(readLightPassTiming(pass.get(), &ns), Result::NotReady);
    setDirection(pass.get(), kDirections[5]);
    host::VulkanHost* h = test::testHost();
    // Two passes in one command buffer and a third in another, each consumer different: the
    // barriers chain from the previous consumer state (synchronization validation checks them).
    Result r1 = Result::VulkanError, r2 = Result::VulkanError, r3 = Result::VulkanError;
    ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
        r1 = recordLightPass(pass.get(), cmd, kShaderConsumer);
        r2 = recordLightPass(pass.get(), cmd, kTransferConsumer);
    }), VK_SUCCESS);
    EXPECT_EQ(r1, Result::Success);
    EXPECT_EQ(r2, Result::Success);
    ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r3 = recordLightPass(pass.get(), cmd, kShaderConsumer); }),
              VK_SUCCESS);
    EXPECT_EQ(r3, Result::Success);
    const LightMapInfo info = lightMapInfo(pass.get());
    EXPECT_EQ(info.layout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    EXPECT_NE(info.view, VkImageView(VK_NULL_HANDLE));
    EXPECT_NE(info.sampler, VkSampler(VK_NULL_HANDLE));
    ASSERT_EQ(readLightPassTiming(pass.get(), &ns), Result::Success);
    EXPECT_GE(ns, 0.0);
    EXPECT_TRUE(std::isfinite(ns));
    // The content after three passes is still that of one pass (the clear really clears).
    const std::vector<uint8_t> bytes =
        h->readImage(info.image, VK_FORMAT_R32G32B32A32_SFLOAT, info.extent, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    std::vector<float> texels(bytes.size() / 4);
    std::memcpy(texels.data(), bytes.data(), bytes.size());
    compareWithReference(foliage, info, texels);
}

TEST_F(LightPass, MemoryQueryNamesTheLightMap) {
    const Foliage foliage = randomLeaves(10, 1, false);
    LightPassDesc desc;
    desc.geometry = foliage.desc();
    desc.width = 256;
    desc.height = 128;
    MemoryReport report;
    ASSERT_EQ(queryLightPassMemory(context.get(), desc, &report), Result::Success);
    bool found = false;
    VkDeviceSize sum = 0;
    for (uint32_t i = 0; i < report.count; ++i) {
        sum += report.entries[i].bytes;
        if (std::strcmp(report.entries[i].name, "light_pass.light_map") == 0) {
            found = true;
            EXPECT_GE(report.entries[i].bytes, VkDeviceSize(256) * 128 * 16);
        }
    }
    EXPECT_TRUE(found);
    EXPECT_EQ(sum, report.totalBytes);
}

TEST_F(LightPass, RefusesBadInput) {
    const Foliage foliage = randomLeaves(10, 2, false);

    LightPassDesc desc;
    // `desc` as it stands is refused: InvalidArgument, no pass, a message naming `what`.
    auto expectRefused = [&](const char* what) {
        SingleTreeLightPass* raw = nullptr;
        test::clearCanopyMessages();
        EXPECT_EQ(createLightPass(context.get(), desc, &raw), Result::InvalidArgument) << what;
        EXPECT_EQ(raw, nullptr) << what;
        EXPECT_TRUE(test::canopyMessageContains(what)) << what;
    };
    desc.geometry = foliage.desc();
    desc.width = 0;
    expectRefused("light map size");
    desc.width = 64;
    desc.init = static_cast<LightMapInit>(7);
    expectRefused("LightPassDesc.init");
    desc.init = LightMapInit::Auto;
    desc.encoding = static_cast<LightMapEncoding>(9);
    expectRefused("LightPassDesc.encoding");
    desc.encoding = LightMapEncoding::Rgba32f;
    desc.fit = static_cast<LightMapFit>(5);
    expectRefused("LightPassDesc.fit");
    desc.fit = LightMapFit::Bounds;

    // Geometry without foliage (all leaf ids 0) is refused by name.
    Foliage occluders = foliage;
    std::fill(occluders.leafIds.begin(), occluders.leafIds.end(), 0u);
    desc.geometry = occluders.desc();
    desc.width = desc.height = 64;
    expectRefused("no foliage triangles");  // the helper's mesh is a FoliageMesh: createFoliageMesh names the problem

    SingleTreePassPtr pass = makePass(context.get(), foliage, 64, 64);
    ASSERT_TRUE(pass);
    host::VulkanHost* h = test::testHost();
    Result r = Result::Success;
    // No ordering rule: before any setLight the helper draws the default light, straight down.
    h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass.get(), cmd, kShaderConsumer); });
    EXPECT_EQ(r, Result::Success) << "recordLightPass before setLight";
    EXPECT_EQ(lightMapInfo(pass.get()).lightDirection[1], -1.f);

    DirectionalLight zero;
    zero.direction[0] = zero.direction[1] = zero.direction[2] = 0.f;
    test::clearCanopyMessages();
    EXPECT_EQ(setLight(pass.get(), zero), Result::InvalidArgument);
    EXPECT_TRUE(test::canopyMessageContains("direction"));
    DirectionalLight nan;
    nan.direction[1] = std::nanf("");
    EXPECT_EQ(setLight(pass.get(), nan), Result::InvalidArgument);

    setDirection(pass.get(), kDirections[0]);
    ImageState undefinedConsumer{};
    h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass.get(), cmd, undefinedConsumer); });
    EXPECT_EQ(r, Result::InvalidArgument) << "consumer layout UNDEFINED";
    EXPECT_EQ(resizeLightMap(pass.get(), 4, 64), Result::InvalidArgument);
    EXPECT_EQ(resizeLightMap(pass.get(), 64, 1u << 30), Result::InvalidArgument);
    EXPECT_EQ(lightMapInfo(pass.get()).extent.width, 64u) << "a refused resize keeps the map";
}

// The frame path's calls the single-tree helper is written over: fitLightPassFrame gives, before any
// record, the matrix the record then draws with (and records nothing); LightPassFrame::keepMap is
// refused before a first raster and afterwards only moves the map to the new consumer state.
TEST_F(LightPass, FramePathFitsBeforeRecordingAndKeepsTheMap) {
    const Foliage foliage = randomLeaves(40, 5, false);
    test::FoliageMeshPtr mesh = test::makeFoliageMesh(context.get(), foliage);
    test::LightPassPtr pass = test::makeInstancedPass(context.get(), 32, 1, 1);
    ASSERT_TRUE(mesh && pass);
    const float identity[12] = {1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f};
    FoliageDraw draw;
    draw.mesh = mesh.get();
    draw.instanceCount = 1;
    draw.transforms = identity;
    LightPassFrame frame;
    frame.light.direction[0] = 0.3f;
    frame.light.direction[2] = 0.2f;
    frame.draws = &draw;
    frame.drawCount = 1;
    frame.consumer = kShaderConsumer;
    host::VulkanHost* h = test::testHost();
    Result r = Result::Success;
    auto record = [&] { ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }), VK_SUCCESS); };
    frame.keepMap = true;
    test::clearCanopyMessages();
    record();
    EXPECT_EQ(r, Result::InvalidArgument) << "keepMap before the first raster";
    EXPECT_TRUE(test::canopyMessageContains("keepMap"));
    frame.keepMap = false;
    ASSERT_EQ(fitLightPassFrame(pass.get(), frame), Result::Success);
    const LightCascadesInfo fitted = lightCascadesInfo(pass.get());
    EXPECT_EQ(lightPassRasterCount(pass.get()), 0u) << "a fit records nothing";
    EXPECT_NE(fitted.cascades[0].texelSize, 0.f);
    record();
    ASSERT_EQ(r, Result::Success);
    const LightCascadesInfo drawn = lightCascadesInfo(pass.get());
    EXPECT_EQ(std::memcmp(fitted.cascades[0].worldToLight, drawn.cascades[0].worldToLight, sizeof drawn.cascades[0].worldToLight), 0);
    EXPECT_NE(drawn.layerViews[0], VkImageView(VK_NULL_HANDLE));
    const std::vector<uint8_t> before = h->readImage(drawn.image, VK_FORMAT_R32G32B32A32_SFLOAT, drawn.extent, drawn.layout);
    frame.keepMap = true;
    frame.consumer = kTransferConsumer;
    record();
    EXPECT_EQ(r, Result::Success);
    EXPECT_EQ(lightPassRasterCount(pass.get()), 1u) << "a kept map is not rasterised again";
    const LightCascadesInfo kept = lightCascadesInfo(pass.get());
    EXPECT_EQ(kept.layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    EXPECT_TRUE(h->readImage(kept.image, VK_FORMAT_R32G32B32A32_SFLOAT, kept.extent, kept.layout) == before) << "contents kept";
}

// Every encoding (LightMapEncoding) against the ray reference: opaque leaves (whole counts, exact in
// every encoding) and mixed transparency (the encodings' stated count tolerances; the stencil
// counts the leaves themselves), both initialisations, the info's encoding fields and the memory query.
TEST_F(LightPass, EveryEncodingMatchesRayReference) {
    const Foliage opaque = randomLeaves(100, 41, false), mixed = randomLeaves(100, 43, true);
    for (LightMapEncoding encoding : {LightMapEncoding::Rgba32f, LightMapEncoding::Rgba16f, LightMapEncoding::Rgba16Unorm,
                                      LightMapEncoding::Rg32fStencil, LightMapEncoding::Rg16UnormStencil})
        for (LightMapInit init : {LightMapInit::LoadOpClear, LightMapInit::Draw, LightMapInit::Auto}) {
            SCOPED_TRACE(testing::Message() << "encoding " << uint32_t(encoding) << " init " << uint32_t(init));
            for (const Foliage* foliage : {&opaque, &mixed}) {
                SingleTreePassPtr pass = makePass(context.get(), *foliage, 80, 64, {}, init, LightMapFit::Bounds, encoding);
                ASSERT_TRUE(pass);
                const LightMapInfo info = lightMapInfo(pass.get());
                EXPECT_EQ(info.encoding, encoding);
                const bool stencil =
                    encoding == LightMapEncoding::Rg32fStencil || encoding == LightMapEncoding::Rg16UnormStencil;
                EXPECT_EQ(info.countView != VK_NULL_HANDLE, stencil);
                EXPECT_EQ(info.countImage != VK_NULL_HANDLE, stencil);
                const VkFormat formats[] = {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT,
                                            VK_FORMAT_R16G16B16A16_UNORM, VK_FORMAT_R32G32_SFLOAT, VK_FORMAT_R16G16_UNORM};
                // Auto draws the empty texel on a CPU device except for the 4-byte texels lavapipe fills fast.
                const bool cpuDevice = test::testHost()->properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
                EXPECT_EQ(lightPassFeatures(pass.get()).initByDraw,
                          init == LightMapInit::Draw ||
                              (init == LightMapInit::Auto && cpuDevice && encoding != LightMapEncoding::Rg16UnormStencil));
                EXPECT_EQ(info.format, formats[uint32_t(encoding)]);
                EXPECT_EQ(info.countFormat != VK_FORMAT_UNDEFINED, stencil);
                double meanOpacity = 0.0;
                for (float a : foliage->transparency) meanOpacity += 1.0 - a;
                meanOpacity = foliage->transparency.empty() ? 1.0 : meanOpacity / double(foliage->transparency.size());
                EXPECT_NEAR(info.countScale, encoding == LightMapEncoding::Rgba16Unorm ? 255.0 : stencil ? meanOpacity : 1.0, 1e-6);
                compareAtDirections(pass.get(), *foliage, {kDirections[3], kDirections[1]});
            }
            const LightPassDesc desc{.geometry = opaque.desc(), .width = 256, .height = 128, .encoding = encoding};
            MemoryReport report;
            ASSERT_EQ(queryLightPassMemory(context.get(), desc, &report), Result::Success);
            bool hasStencil = false;
            for (uint32_t i = 0; i < report.count; ++i) {
                if (std::strcmp(report.entries[i].name, "light_pass.count_stencil") == 0) hasStencil = true;
                if (std::strcmp(report.entries[i].name, "light_pass.light_map") == 0) {
                    EXPECT_GE(report.entries[i].bytes,
                              VkDeviceSize(256) * 128 * (encoding == LightMapEncoding::Rgba32f ? 16
                                                         : encoding == LightMapEncoding::Rg16UnormStencil ? 4 : 8));
                }
            }
            EXPECT_EQ(hasStencil,
                      encoding == LightMapEncoding::Rg32fStencil || encoding == LightMapEncoding::Rg16UnormStencil);
        }
}

// CANOPY_LIGHT_BENCH=1: GPU time of the pass for 4000 and 40000 random leaf quads at 1024^2.
TEST_F(LightPass, Benchmark) {
    if (test::env("CANOPY_LIGHT_BENCH") != "1") GTEST_SKIP() << "set CANOPY_LIGHT_BENCH=1 to time the pass";
    host::VulkanHost* h = test::testHost();
    for (uint32_t leaves : {4000u, 40000u}) {
        const Foliage foliage = randomLeaves(leaves, 99, true, 0.02f, 0.06f);
        SingleTreePassPtr pass = makePass(context.get(), foliage, 1024, 1024);
        ASSERT_TRUE(pass);
        setDirection(pass.get(), kDirections[3]);
        std::vector<double> times;
        for (int run = 0; run < 6; ++run) {
            h->submitAndWait([&](VkCommandBuffer cmd) { recordLightPass(pass.get(), cmd, kShaderConsumer); });
            double ns = 0;
            ASSERT_EQ(readLightPassTiming(pass.get(), &ns), Result::Success);
            if (run > 0) times.push_back(ns);  // the first run pays the JIT and the upload
        }
        std::sort(times.begin(), times.end());
        std::printf("light pass, %u leaves (%u triangles), 1024x1024: median %.3f ms (min %.3f, max %.3f) on %s\n",
                    leaves, leaves * 2, times[times.size() / 2] * 1e-6, times.front() * 1e-6, times.back() * 1e-6,
                    h->deviceDescription().c_str());
    }
}
}  // namespace light_pass_suite

// The two ways of driving a light pass do not mix, by type: each call below compiles for its own
// handle only (a frame pass handed to the setters, or a single-tree pass to recordLightPassFrame, is a
// compile error, where both once shared LightPass* and were told apart at run time).
template <class Pass>
concept RecordsSingleTree = requires(Pass* pass, VkCommandBuffer cmd, ImageState consumer) { recordLightPass(pass, cmd, consumer); };
template <class Pass>
concept SetsLight = requires(Pass* pass, DirectionalLight light) { setLight(pass, light); };
template <class Pass>
concept SetsWind = requires(Pass* pass, const WindDesc* wind) { setWind(pass, wind); };
template <class Pass>
concept ReadsLightMapInfo = requires(const Pass* pass) { lightMapInfo(pass); };
template <class Pass>
concept RecordsFrame = requires(Pass* pass, VkCommandBuffer cmd, const LightPassFrame& frame) {
    recordLightPassFrame(pass, cmd, frame);
};
template <class Pass>
concept ReadsCascades = requires(const Pass* pass) { lightCascadesInfo(pass); };

TEST(LightPassTypes, FrameAndSingleTreePassesDoNotMix) {
    static_assert(RecordsSingleTree<SingleTreeLightPass> && !RecordsSingleTree<LightPass>);
    static_assert(SetsLight<SingleTreeLightPass> && !SetsLight<LightPass>);
    static_assert(SetsWind<SingleTreeLightPass> && !SetsWind<LightPass>);
    static_assert(ReadsLightMapInfo<SingleTreeLightPass> && !ReadsLightMapInfo<LightPass>);
    static_assert(RecordsFrame<LightPass> && !RecordsFrame<SingleTreeLightPass>);
    static_assert(ReadsCascades<LightPass> && !ReadsCascades<SingleTreeLightPass>);
    static_assert(!std::is_convertible_v<SingleTreeLightPass*, LightPass*> && !std::is_convertible_v<LightPass*, SingleTreeLightPass*>);
    SUCCEED() << "checked at compile time";
}
