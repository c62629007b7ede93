// canopy_lighting_error: how far the self-shadow models of glsl/canopy_lighting.glsl are from the
// exact answer, on procedural trees with three crown shapes.
//
// For a light direction, Canopy's light pass renders the map on the GPU; a compute shader that
// includes canopy_lighting.glsl (the shipped functions) evaluates, at sample points on the leaves
// (every leaf's centre plus --points-per-leaf random points on it), Eq. 4 as the paper writes it,
// the transmittance model and the stepped model, reading the texel the point falls in. On the CPU,
// the independent ray caster (ctest/reference/ray_cast.h) gives the exact leaves between the light
// and each point and the exact transmittance prod(alpha_i) over them. Reported per crown, model and
// map size:
//   leaves in front:  Eq. 4 -> Nc * f (Nc = the map's count, as Eq. 4 reads it),
//                     transmittance -> W * f / (1 - alpha) (the leaf count the model assumes),
//                     stepped -> its opacity-weighted front count / (1 - alpha),
//   light:            Eq. 4's L = alpha * Nc * (1 - f), and each model's T, against exact prod(alpha_i),
// as mean absolute error, RMS and 95th percentile of the absolute error.
// Receivers (sect. 3.3): a grid on the ground plane y = 0 under the crown's shadow and random points
// on the trunk and branches (inside the crown, where the partial depth fraction matters) get the
// receiver term of each model with the scene's mean leaf transparency, against the exact
// transmittance prod(alpha_i) over every leaf on the ray from the point to the light.
// Ray-exact rows: the transmittance and stepped formulas evaluated on the CPU with the exact Zn, Zf
// and count of the ray through each point itself (no texels): what each model would give with an
// infinitely fine map. The difference to the map rows is the texel footprint's share of the error.
// Output lines (the smoke test checks their form; `canopy report` reads the eq4 / transmittance /
// receivers= lines):
//   crown=<c> map=<n> light_pass_ms=<x> model=<eq4|transmittance|stepped> leaves_mae=.. leaves_rms=.. leaves_p95=.. light_mae=.. light_rms=.. light_p95=..
//   crown=<c> map=<n> receivers=<ground|wood> points=<n> shadowed=<n> visibility_mae=.. visibility_rms=.. visibility_p95=.. exact_mean=..   (transmittance)
//   crown=<c> map=<n> receiver_set=<ground|wood> model=stepped points=<n> visibility_mae=.. visibility_rms=.. visibility_p95=..
//   crown=<c> ray_exact model=<transmittance|stepped> set=<leaves|ground|wood> light_mae=.. light_rms=.. light_p95=..
//   crown=<c> map=<n> fit=<bounds|foliage> texel_x=.. texel_y=.. depth_range=..   (world units)
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "gpu_helpers.h"
#include "lighting_error_comp.h"
#include "ray_cast.h"

using namespace canopy;

namespace {

// The crowns measured: the default tree's near-ball, a flat wide crown and a tall narrow one, all
// with the default tree's 4000 leaves (--leaves overrides), branches and leaf transparency.
struct CrownShape {
    const char* name;
    float height, radius, halfHeight;  // ProceduralTreeParams; halfHeight 0 = the default 0.35 height
};
constexpr CrownShape kCrowns[] = {
    {"ball", 6.f, 2.2f, 0.f},    // the default tree: radii (2.2, 2.1, 2.2)
    {"flat", 6.f, 3.4f, 0.8f},   // radii (3.4, 0.8, 3.4)
    {"tall", 9.f, 1.3f, 3.2f},   // radii (1.3, 3.2, 1.3)
};

struct Options {
    uint32_t leaves = 0;  // 0 = the default tree's count
    std::vector<uint32_t> sizes{256, 512, 1024, 2048};
    std::vector<const CrownShape*> crowns{&kCrowns[0]};
    uint32_t pointsPerLeaf = 2;  // random points per leaf, besides its centre
    uint32_t woodPoints = 2000;  // random receiver points on the trunk and branches
    uint32_t reps = 5;
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
    bool markdown = false;
    LightMapFit fit = LightPassDesc{}.fit;  // the library's default
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;
    bool mixedTransparency = false;  // per-leaf transparencies spread over [0.1, 0.6] instead of 0.3
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"both self-shadow models against exact ray counts, per light-map size", "canopy_lighting_error"};
    app.add_option_function<std::string>(
        "--crowns",
        [o](const std::string& text) {
            o->crowns.clear();
            std::stringstream names(text);
            std::string name;
            while (std::getline(names, name, ',')) {
                const auto found = std::find_if(std::begin(kCrowns), std::end(kCrowns), [&](const CrownShape& c) { return name == c.name; });
                if (found == std::end(kCrowns)) throw CLI::ValidationError("--crowns", "'" + name + "' is not ball, flat or tall");
                o->crowns.push_back(&*found);
            }
            if (o->crowns.empty()) throw CLI::ValidationError("--crowns", "empty list");
        },
        "crown shapes of the procedural tree (ball = the default tree; default: ball)");
    bench::addUint(app, "--leaves", &o->leaves, 0, 0xFFFFFFFFu, "leaves of the procedural tree (0 = its default count)");
    bench::addList(app, "--sizes", &o->sizes, 8, 4096, "light map sizes");
    bench::addUint(app, "--points-per-leaf", &o->pointsPerLeaf, 0, 64, "random points per leaf, besides its centre");
    bench::addUint(app, "--wood-points", &o->woodPoints, 0, 1000000, "random receiver points on the trunk and branches");
    bench::addUint(app, "--reps", &o->reps, 1, 0xFFFFFFFFu, "timed repetitions of the light pass");
    bench::addDirection(app, "--light", o->light, "light direction x,y,z");
    bench::addFit(app, "--fit", &o->fit, "what the light projection is fitted to (LightPassDesc::fit; default: the library's)");
    bench::addEncoding(app, "--encoding", &o->encoding, "the light map's encoding (LightPassDesc::encoding; default rgba32f)");
    app.add_flag("--mixed-transparency", o->mixedTransparency, "each leaf's transparency drawn from [0.1, 0.6] (fixed seed) instead of 0.3");
    app.add_flag("--markdown", o->markdown, "also print the tables as markdown");
    return bench::parseCommandLine(app, argc, argv);
}

// The procedural tree of a crown shape, foliage packed for the light pass (as bench::makeTree).
bench::Foliage makeCrownTree(const CrownShape& crown, uint32_t leafCount, bool mixedTransparency) {
    scene::ProceduralTreeParams params;
    if (leafCount > 0) params.leafCount = leafCount;
    params.height = crown.height;
    params.crownRadius = crown.radius;
    params.crownHalfHeight = crown.halfHeight;
    params.ground = false;
    bench::Foliage f;
    f.scene = scene::makeProceduralTree(params);
    f.geometry = scene::buildCanopyGeometry(f.scene, /*includeOccluders*/ false);
    if (mixedTransparency) {
        // The same fixed LCG as the sample points: the same transparencies on every run.
        uint64_t state = 0x9e3779b97f4a7c15ull;
        for (float& t : f.geometry.leafTransparency) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            t = float(0.1 + 0.5 * (double(state >> 11) * (1.0 / 9007199254740992.0)));
        }
    }
    f.leafCount = f.geometry.leafCount;
    f.triangleCount = uint32_t(f.geometry.indices.size() / 3);
    return f;
}

struct SamplePoint {
    glm::dvec3 position;
    glm::dvec3 normal;  // the leaf's (or receiver surface's) unit normal
    uint32_t leafId;    // 0 for a receiver point (no own leaf to exclude)
    double alpha;       // this leaf's transparency (receivers: the scene's mean)
    uint32_t exactLeaves = 0;
    double exactTransmittance = 1.0;
    // The ray through the point itself (own leaf included): nearest / farthest leaf depth relative
    // to the point along the light, opacity-weighted count; rayNear > rayFar when it hits none.
    double rayNear = INFINITY, rayFar = -INFINITY, rayWeight = 0.0;
};

using bench::FixedRandom;

// Sample points: per leaf, the centroid of its triangles and `extra` uniform random points on it.
std::vector<SamplePoint> samplePoints(const scene::CanopyGeometry& g, uint32_t extra) {
    std::vector<std::vector<uint32_t>> trianglesOfLeaf(g.leafCount + 1);
    for (uint32_t t = 0; t < g.indices.size() / 3; ++t) trianglesOfLeaf[g.leafIds[g.indices[3 * t]]].push_back(t);
    auto vertex = [&](uint32_t index) {
        return glm::dvec3(g.positions[3 * index], g.positions[3 * index + 1], g.positions[3 * index + 2]);
    };
    FixedRandom random{0x853c49e6748fea9bull};
    std::vector<SamplePoint> points;
    for (uint32_t leaf = 1; leaf <= g.leafCount; ++leaf) {
        const auto& tris = trianglesOfLeaf[leaf];
        if (tris.empty()) continue;
        std::vector<double> areas;
        double total = 0;
        glm::dvec3 centroid(0), normalSum(0);
        for (uint32_t t : tris) {
            const glm::dvec3 a = vertex(g.indices[3 * t]), b = vertex(g.indices[3 * t + 1]), c = vertex(g.indices[3 * t + 2]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            const double area = 0.5 * glm::length(cross);
            areas.push_back(area);
            total += area;
            centroid += area * (a + b + c) / 3.0;
            normalSum += 0.5 * cross;
        }
        if (!(total > 0)) continue;
        const double alpha = g.leafTransparency[leaf - 1];
        const glm::dvec3 normal = glm::normalize(normalSum);
        points.push_back({centroid / total, normal, leaf, alpha});
        for (uint32_t k = 0; k < extra; ++k) {
            const uint32_t t = tris[random.pickByArea(areas, total)];
            const glm::dvec3 a = vertex(g.indices[3 * t]), b = vertex(g.indices[3 * t + 1]), c = vertex(g.indices[3 * t + 2]);
            points.push_back({random.pointOnTriangle(a, b, c), normal, leaf, alpha});
        }
    }
    return points;
}

// Receiver points. Ground: a kGroundGrid^2 grid on y = 0 over the rectangle the crown's bounding box
// shades along the light. Wood: `count` area-weighted random points on the scene's occluders
// (trunk, branches), lifted 1e-4 along the face normal.
using bench::kGroundGrid;
std::vector<SamplePoint> groundPoints(const scene::CanopyGeometry& g, const glm::dvec3& lightDirection, double sceneAlpha) {
    std::vector<SamplePoint> out;
    for (const glm::dvec3& p : bench::groundGrid(g.positions, lightDirection))
        out.push_back({p, glm::dvec3(0, 1, 0), 0u, sceneAlpha});
    return out;
}

std::vector<SamplePoint> woodPoints(const scene::Scene& s, uint32_t count, double sceneAlpha) {
    struct Tri {
        glm::dvec3 a, b, c;
    };
    std::vector<Tri> tris;
    std::vector<double> areas;
    double total = 0;
    for (const scene::Primitive& p : s.primitives) {
        if (p.surface == scene::SurfaceClass::Foliage || p.name == "ground") continue;
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            const glm::dvec3 a(p.positions[p.indices[t]]), b(p.positions[p.indices[t + 1]]), c(p.positions[p.indices[t + 2]]);
            const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
            if (!(area > 0)) continue;
            tris.push_back({a, b, c});
            areas.push_back(area);
            total += area;
        }
    }
    std::vector<SamplePoint> out;
    if (tris.empty()) return out;
    FixedRandom random{0x2545f4914f6cdd1dull};
    for (uint32_t k = 0; k < count; ++k) {
        const Tri& t = tris[random.pickByArea(areas, total)];
        const glm::dvec3 n = glm::normalize(glm::cross(t.b - t.a, t.c - t.a));
        out.push_back({random.pointOnTriangle(t.a, t.b, t.c) + 1e-4 * n, n, 0u, sceneAlpha});
    }
    return out;
}

// Exact leaves between the light and each point (distinct leaf ids hit by the ray from the point
// towards the light, its own leaf excluded) with the reference ray caster, and the statistics of
// the whole line through the point (own leaf included) for the ray-exact rows; a uniform grid over
// the plane across the light only narrows the triangles each ray is tested against.
void exactCounts(const scene::CanopyGeometry& g, const glm::dvec3& lightDirection, std::vector<SamplePoint>* points) {
    const std::vector<reference::Triangle> tris = reference::trianglesFrom(g.positions, g.indices, g.leafIds);
    const glm::dvec3 helper = std::abs(lightDirection.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 ax = glm::normalize(glm::cross(helper, lightDirection)), ay = glm::cross(lightDirection, ax);
    auto project = [&](const glm::dvec3& p) { return glm::dvec2(glm::dot(p, ax), glm::dot(p, ay)); };
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    double extent = 0;
    for (const auto& t : tris)
        for (const glm::dvec3* p : {&t.a, &t.b, &t.c}) {
            lo = glm::min(lo, project(*p));
            hi = glm::max(hi, project(*p));
            extent = std::max(extent, glm::length(*p));
        }
    constexpr int kGrid = 128;
    const glm::dvec2 cell = glm::max((hi - lo) / double(kGrid), glm::dvec2(1e-12));
    std::vector<std::vector<uint32_t>> grid(kGrid * kGrid);
    auto cellOf = [&](double v, int axis) {
        return std::clamp(int(std::floor((v - lo[axis]) / cell[axis])), 0, kGrid - 1);
    };
    for (uint32_t i = 0; i < tris.size(); ++i) {
        const glm::dvec2 a = project(tris[i].a), b = project(tris[i].b), c = project(tris[i].c);
        const glm::dvec2 tlo = glm::min(a, glm::min(b, c)), thi = glm::max(a, glm::max(b, c));
        for (int y = cellOf(tlo.y, 1); y <= cellOf(thi.y, 1); ++y)
            for (int x = cellOf(tlo.x, 0); x <= cellOf(thi.x, 0); ++x) grid[y * kGrid + x].push_back(i);
    }
    struct LineHit {
        uint32_t leafId;
        double depth;  // along the light, relative to the point (negative: in front of it)
    };
    std::vector<LineHit> line;
    for (SamplePoint& p : *points) {
        const glm::dvec2 q = project(p.position);
        const auto& candidates = grid[cellOf(q.y, 1) * kGrid + cellOf(q.x, 0)];
        // The whole line: from far before the scene along the light.
        const double back = 4.0 * extent + 1.0;
        const glm::dvec3 origin = p.position - back * lightDirection;
        line.clear();
        for (uint32_t i : candidates) {
            reference::Hit hit;
            if (!reference::intersect(origin, lightDirection, tris[i], &hit)) continue;
            const double depth = hit.t - back;
            auto same = std::find_if(line.begin(), line.end(), [&](const LineHit& h) { return h.leafId == tris[i].leafId; });
            if (same == line.end()) line.push_back({tris[i].leafId, depth});
            else same->depth = std::min(same->depth, depth);
        }
        p.exactLeaves = 0;
        p.exactTransmittance = 1.0;
        p.rayNear = INFINITY, p.rayFar = -INFINITY, p.rayWeight = 0.0;
        for (const LineHit& h : line) {
            const double alpha = g.leafTransparency[h.leafId - 1];
            // In front: between the light and the point, the own leaf excluded.
            if (h.leafId != p.leafId && h.depth < -1e-9) {
                ++p.exactLeaves;
                p.exactTransmittance *= alpha;
            }
            // The line's statistics: a leaf point's own leaf sits at depth 0 exactly.
            const double depth = h.leafId == p.leafId ? 0.0 : h.depth;
            p.rayNear = std::min(p.rayNear, depth);
            p.rayFar = std::max(p.rayFar, depth);
            p.rayWeight += 1.0 - alpha;
        }
    }
}

// The models on the exact statistics of the point's own ray (the ray-exact rows): the point is at
// depth 0, rayNear/rayFar/rayWeight its line's Zn, Zf, W. Written from docs/lighting.md's formulas.
double rayExactTransmittance(const SamplePoint& p, bool receiver) {
    if (!(p.rayWeight > 0)) return 1.0;
    const double span = p.rayFar - p.rayNear;
    double f = span > 0 ? std::clamp((0.0 - p.rayNear) / span, 0.0, 1.0) : 0.0;
    if (receiver) f = 0.0 >= p.rayFar ? 1.0 : 0.0 <= p.rayNear ? 0.0 : f;
    const double a = std::max(p.alpha, 1e-6);
    return a < 1.0 ? std::pow(a, p.rayWeight * f / (1.0 - a)) : std::exp(-p.rayWeight * f);
}
// The others are represented by the scene's mean transparency (as the shader's stepped call).
double rayExactStepped(const SamplePoint& p, bool receiver, double sceneAlpha) {
    if (!(p.rayWeight > 0)) return 1.0;
    const double a = std::max(sceneAlpha, 1e-6), o = std::max(1.0 - a, 1e-6), w = p.rayWeight;
    const double own = std::max(1.0 - std::max(p.alpha, 1e-6), 1e-6);
    const double t = p.rayFar > p.rayNear ? (0.0 - p.rayNear) / (p.rayFar - p.rayNear) : 0.0;
    // Whole leaves between the ends, pulled towards the nearer whole count (floor + smoothstep).
    auto between = [&](double weightBetween) {
        const double k = std::max(weightBetween, 0.0) / o * t, whole = std::floor(k), f = k - whole;
        return o * (1.0 + whole + f * f * (3.0 - 2.0 * f));
    };
    double front = 0.0;
    if (receiver) {
        front = !(0.0 > p.rayNear) ? 0.0 : 0.0 >= p.rayFar ? w : std::min(between(w - 2.0 * o), w);
    } else {
        const double others = std::max(w - own, 0.0);
        front = !(0.0 > p.rayNear) ? 0.0 : 0.0 >= p.rayFar ? others : std::min(between(others - 2.0 * o), others);
    }
    return std::exp(front * (a < 1.0 ? std::log(a) / o : -1.0));
}

// The compute evaluator: points (position + transparency, normal) in; per point 4 vec4 out
// (lighting_error.comp).
class Evaluator {
public:
    static constexpr uint32_t kResultFloats = 16;
    Evaluator(host::VulkanHost& h, const std::vector<SamplePoint>& points)
        : host_(h),
          count_(uint32_t(points.size())),
          kernel_(h, lighting_error_comp, sizeof lighting_error_comp, /*storageBuffers=*/2, /*sampledImage=*/true,
                  sizeof(Push), /*sampledImageCount=*/2) {
        // The count binding needs an image for the RGBA encodings too: a 1x1 zero stencil.
        const uint8_t zero = 0;
        standIn_ = h.createImage(VK_FORMAT_S8_UINT, {1, 1}, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                 VK_IMAGE_ASPECT_STENCIL_BIT);
        test::uploadImage(h, standIn_.image, {1, 1}, &zero, 1, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                          VK_IMAGE_ASPECT_STENCIL_BIT);
        pointBuffer_ = h.createBuffer(points.size() * 32, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        resultBuffer_ = h.createBuffer(points.size() * kResultFloats * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        float* dst = static_cast<float*>(pointBuffer_.mapped);
        for (size_t i = 0; i < points.size(); ++i) {
            const SamplePoint& p = points[i];
            const float values[8] = {float(p.position.x), float(p.position.y), float(p.position.z), float(p.alpha),
                                     float(p.normal.x),   float(p.normal.y),   float(p.normal.z),   0.f};
            std::memcpy(dst + 8 * i, values, sizeof values);
        }
    }
    ~Evaluator() {
        host_.destroy(pointBuffer_);
        host_.destroy(resultBuffer_);
        host_.destroy(standIn_);
    }

    // Points the set at the current light map (its handles change with resizeLightMap).
    void bind(const LightMapInfo& info, float sceneAlpha) {
        const bool stencil = info.countView != VK_NULL_HANDLE;
        const VkDescriptorImageInfo images[2] = {
            {info.sampler, info.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
            {info.sampler, stencil ? info.countView : standIn_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
        kernel_.bind({pointBuffer_.buffer, resultBuffer_.buffer}, images);
        std::memcpy(push_.m, info.worldToLight, sizeof push_.m);
        push_.count[0] = count_;
        push_.count[1] = stencil ? 1u : 0u;
        push_.count[2] = uint32_t(info.encoding);
        push_.receivers[0] = sceneAlpha;
        push_.receivers[1] = info.countScale;
    }

    // Results are read on the host after the fence (the kernel makes them visible to it).
    void record(VkCommandBuffer cmd) { kernel_.record(cmd, &push_, sizeof push_, count_); }
    const float* results() const { return static_cast<const float*>(resultBuffer_.mapped); }

private:
    struct Push {
        float m[16];
        uint32_t count[4];
        float receivers[4];
    };
    host::VulkanHost& host_;
    uint32_t count_;
    test::ComputeKernel kernel_;
    host::HostBuffer pointBuffer_, resultBuffer_;
    host::HostImage standIn_{};
    Push push_{};
};

using bench::ErrorStats;

constexpr int kLeafModels = 3;
const char* const kLeafModelNames[kLeafModels] = {"eq4", "transmittance", "stepped"};
const char* const kLeafModelTitles[kLeafModels] = {"Eq. 4 (paper)", "transmittance", "stepped"};
const char* const kReceiverSets[2] = {"ground", "wood"};

// One map size of one crown: errors per leaf model, and per receiver set and model (0 transmittance, 1 stepped).
struct Row {
    const char* crown;
    uint32_t size;
    double ms;
    ErrorStats leaves[kLeafModels], light[kLeafModels];
    ErrorStats receivers[2][2];
    uint32_t empty;
};

// The sample points of one crown, leaves first, then the ground, then the wood.
struct PointSet {
    std::vector<SamplePoint> points;
    size_t leafEnd = 0, groundEnd = 0;
    double sceneAlpha = 0;
    size_t begin(int set) const { return set == 0 ? leafEnd : groundEnd; }
    size_t end(int set) const { return set == 0 ? groundEnd : points.size(); }
};

PointSet makePoints(const bench::Foliage& foliage, const Options& options, const glm::dvec3& lightDirection) {
    PointSet ps;
    ps.points = samplePoints(foliage.geometry, options.pointsPerLeaf);
    ps.leafEnd = ps.points.size();
    // The receiver term's representative transparency: the scene's mean, as the sample renderer uses.
    for (float t : foliage.geometry.leafTransparency) ps.sceneAlpha += t;
    ps.sceneAlpha /= double(std::max<size_t>(foliage.geometry.leafTransparency.size(), 1));
    const std::vector<SamplePoint> ground = groundPoints(foliage.geometry, lightDirection, ps.sceneAlpha);
    const std::vector<SamplePoint> wood = woodPoints(foliage.scene, options.woodPoints, ps.sceneAlpha);
    ps.points.insert(ps.points.end(), ground.begin(), ground.end());
    ps.points.insert(ps.points.end(), wood.begin(), wood.end());
    ps.groundEnd = ps.leafEnd + ground.size();
    exactCounts(foliage.geometry, lightDirection, &ps.points);
    return ps;
}

// The ray-exact rows of one crown (CPU only).
void printRayExact(const char* crown, const PointSet& ps) {
    for (int model = 0; model < 2; ++model)
        for (int set = 0; set < 3; ++set) {
            const size_t begin = set == 0 ? 0 : ps.begin(set - 1), end = set == 0 ? ps.leafEnd : ps.end(set - 1);
            std::vector<double> errors;
            for (size_t i = begin; i < end; ++i) {
                const SamplePoint& p = ps.points[i];
                const double v = model == 0 ? rayExactTransmittance(p, set > 0) : rayExactStepped(p, set > 0, ps.sceneAlpha);
                errors.push_back(std::abs(v - p.exactTransmittance));
            }
            const ErrorStats e = bench::errorStats(errors);
            std::printf("crown=%s ray_exact model=%s set=%s light_mae=%.4f light_rms=%.4f light_p95=%.4f\n", crown,
                        model == 0 ? "transmittance" : "stepped", set == 0 ? "leaves" : kReceiverSets[set - 1], e.mae,
                        e.rms, e.p95);
        }
}

// Errors of the evaluated results at one map size; prints the lines of that size.
Row errorsAt(const char* crown, uint32_t size, double ms, const PointSet& ps, const float* res) {
    constexpr uint32_t R = Evaluator::kResultFloats;
    std::vector<double> leafErr[kLeafModels], lightErr[kLeafModels];
    Row row{crown, size, ms, {}, {}, {}, 0};
    for (size_t i = 0; i < ps.leafEnd; ++i) {
        const float* r = res + R * i;
        const double eq4 = r[0], T = r[1], W = r[2], f = r[3], stepped = r[12], steppedFront = r[13];
        row.empty += r[7] > 0.5f ? 1u : 0u;
        const SamplePoint& p = ps.points[i];
        const double opacity = 1.0 - p.alpha;
        const double estimates[kLeafModels] = {W * f, opacity > 0 ? W * f / opacity : 0.0,
                                               opacity > 0 ? steppedFront / opacity : 0.0};
        const double light[kLeafModels] = {eq4, T, stepped};
        for (int m = 0; m < kLeafModels; ++m) {
            leafErr[m].push_back(std::abs(estimates[m] - p.exactLeaves));
            lightErr[m].push_back(std::abs(light[m] - p.exactTransmittance));
        }
    }
    // Receivers: visibility against the exact transmittance, ground and wood apart.
    for (int set = 0; set < 2; ++set) {
        std::vector<double> errors[2];
        uint32_t shadowed = 0;
        double exactMean = 0;
        for (size_t i = ps.begin(set); i < ps.end(set); ++i) {
            const double exact = ps.points[i].exactTransmittance;
            for (int m = 0; m < 2; ++m) errors[m].push_back(std::abs(double(res[R * i + 8 + m]) - exact));
            shadowed += exact < 1.0 ? 1u : 0u;
            exactMean += exact;
        }
        const size_t n = ps.end(set) - ps.begin(set);
        for (int m = 0; m < 2; ++m) row.receivers[set][m] = bench::errorStats(errors[m]);
        const ErrorStats& e = row.receivers[set][0];
        std::printf("crown=%s map=%u receivers=%s points=%zu shadowed=%u visibility_mae=%.4f visibility_rms=%.4f "
                    "visibility_p95=%.4f exact_mean=%.4f\n",
                    crown, size, kReceiverSets[set], n, shadowed, e.mae, e.rms, e.p95, n > 0 ? exactMean / double(n) : 0.0);
        const ErrorStats& s = row.receivers[set][1];
        std::printf("crown=%s map=%u receiver_set=%s model=stepped points=%zu visibility_mae=%.4f visibility_rms=%.4f "
                    "visibility_p95=%.4f\n",
                    crown, size, kReceiverSets[set], n, s.mae, s.rms, s.p95);
    }
    for (int m = 0; m < kLeafModels; ++m) {
        row.leaves[m] = bench::errorStats(leafErr[m]);
        row.light[m] = bench::errorStats(lightErr[m]);
        std::printf("crown=%s map=%u light_pass_ms=%.3f model=%s leaves_mae=%.3f leaves_rms=%.3f leaves_p95=%.3f "
                    "light_mae=%.4f light_rms=%.4f light_p95=%.4f\n",
                    crown, size, ms, kLeafModelNames[m], row.leaves[m].mae, row.leaves[m].rms, row.leaves[m].p95,
                    row.light[m].mae, row.light[m].rms, row.light[m].p95);
    }
    std::printf("crown=%s map=%u samples_on_empty_texels=%u\n", crown, size, row.empty);
    std::fflush(stdout);
    return row;
}

// One crown: its tree, points and exact answers, the light pass at every size, the evaluation.
bool measureCrown(host::VulkanHost& host, Context* context, const Options& options, const CrownShape& crown,
                  std::vector<Row>* rows) {
    const bench::Foliage foliage = makeCrownTree(crown, options.leaves, options.mixedTransparency);
    const glm::dvec3 lightDirection = glm::normalize(glm::dvec3(options.light[0], options.light[1], options.light[2]));
    const PointSet ps = makePoints(foliage, options, lightDirection);
    double meanExact = 0, meanT = 0;
    uint32_t maxExact = 0;
    for (size_t i = 0; i < ps.leafEnd; ++i) {
        meanExact += ps.points[i].exactLeaves;
        meanT += ps.points[i].exactTransmittance;
        maxExact = std::max(maxExact, ps.points[i].exactLeaves);
    }
    meanExact /= double(std::max<size_t>(ps.leafEnd, 1));
    meanT /= double(std::max<size_t>(ps.leafEnd, 1));
    std::printf("crown=%s tree leaves=%u triangles=%u crown_radii=(%g, %g, %g) light=(%g, %g, %g) samples=%zu (centre + %u "
                "random per leaf) encoding=%s fit=%s transparency=%s\n",
                crown.name, foliage.leafCount, foliage.triangleCount, double(crown.radius),
                double(crown.halfHeight > 0 ? crown.halfHeight : 0.35f * crown.height), double(crown.radius),
                lightDirection.x, lightDirection.y, lightDirection.z, ps.leafEnd, options.pointsPerLeaf,
                bench::encodingName(options.encoding), options.fit == LightMapFit::Foliage ? "foliage" : "bounds",
                options.mixedTransparency ? "mixed(0.1..0.6)" : "0.3");
    std::printf("crown=%s receiver_points ground=%zu ground_grid=%ux%u wood=%zu scene_alpha=%.3f (ground: y = 0 under the "
                "crown; wood: trunk and branches)\n",
                crown.name, ps.groundEnd - ps.leafEnd, kGroundGrid, kGroundGrid, ps.points.size() - ps.groundEnd,
                ps.sceneAlpha);
    std::printf("crown=%s exact: mean leaves in front %.3f (max %u), mean transmittance %.4f\n", crown.name, meanExact,
                maxExact, meanT);
    printRayExact(crown.name, ps);

    const uint32_t firstSize = options.sizes.front();
    const LightPassDesc desc{.geometry = foliage.geometry.geometry(), .masks = foliage.geometry.masks(), .width = firstSize,
                             .height = firstSize, .fit = options.fit, .encoding = options.encoding};
    SingleTreeLightPass* rawPass = nullptr;
    if (createLightPass(context, desc, &rawPass) != Result::Success) {
        std::fprintf(stderr, "error: createLightPass failed\n");
        return false;
    }
    bench::SingleTreePassPtr pass(rawPass);
    DirectionalLight light;
    std::memcpy(light.direction, options.light, sizeof light.direction);
    if (setLight(pass.get(), light) != Result::Success) return false;

    const ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                              VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    Evaluator evaluator(host, ps.points);
    for (uint32_t size : options.sizes) {
        if (resizeLightMap(pass.get(), size, size) != Result::Success) return false;
        const LightMapInfo info = lightMapInfo(pass.get());
        evaluator.bind(info, float(ps.sceneAlpha));
        // The fit's texel size (world units) and depth range: rows of the orthographic matrix.
        const glm::dvec3 rowX(info.worldToLight[0], info.worldToLight[4], info.worldToLight[8]);
        const glm::dvec3 rowY(info.worldToLight[1], info.worldToLight[5], info.worldToLight[9]);
        const glm::dvec3 rowZ(info.worldToLight[2], info.worldToLight[6], info.worldToLight[10]);
        std::printf("crown=%s map=%u fit=%s texel_x=%.6f texel_y=%.6f depth_range=%.4f\n", crown.name, size,
                    options.fit == LightMapFit::Foliage ? "foliage" : "bounds", 2.0 / (size * glm::length(rowX)),
                    2.0 / (size * glm::length(rowY)), 1.0 / glm::length(rowZ));
        std::vector<double> times;
        // The first submission pays the JIT: one untimed, then reps timed; the last one evaluates.
        for (uint32_t rep = 0; rep <= options.reps; ++rep) {
            Result r = Result::Success;
            const bool last = rep == options.reps;
            if (host.submitAndWait([&](VkCommandBuffer cmd) {
                    r = recordLightPass(pass.get(), cmd, consumer);
                    if (last) evaluator.record(cmd);
                }) != VK_SUCCESS ||
                r != Result::Success) {
                std::fprintf(stderr, "error: light pass submission failed at map %u\n", size);
                return false;
            }
            double ns = 0;
            if (readLightPassTiming(pass.get(), &ns) != Result::Success) return false;
            if (rep > 0) times.push_back(ns);
        }
        rows->push_back(errorsAt(crown.name, size, bench::median(times) * 1e-6, ps, evaluator.results()));
    }
    return true;
}

void printMarkdown(const std::vector<Row>& rows) {
    std::printf("\n| crown | map | light pass (ms) | model | leaves in front: MAE | RMS | p95 | light: MAE | RMS | p95 |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
        for (int m = 0; m < kLeafModels; ++m)
            std::printf("| %s | %u | %.3f | %s | %.3f | %.3f | %.3f | %.4f | %.4f | %.4f |\n", r.crown, r.size, r.ms,
                        kLeafModelTitles[m], r.leaves[m].mae, r.leaves[m].rms, r.leaves[m].p95, r.light[m].mae,
                        r.light[m].rms, r.light[m].p95);
    std::printf("\n| crown | map | receivers | transmittance MAE | RMS | stepped MAE | RMS |\n|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
        for (int set = 0; set < 2; ++set)
            std::printf("| %s | %u | %s | %.4f | %.4f | %.4f | %.4f |\n", r.crown, r.size, kReceiverSets[set],
                        r.receivers[set][0].mae, r.receivers[set][0].rms, r.receivers[set][1].mae, r.receivers[set][1].rms);
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    if (!parseArgs(argc, argv, &options)) return 2;
    const auto start = std::chrono::steady_clock::now();

    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;

    std::vector<Row> rows;
    for (const CrownShape* crown : options.crowns)
        if (!measureCrown(*host, context.get(), options, *crown, &rows)) return 1;
    if (options.markdown) printMarkdown(rows);
    context.reset();
    host.reset();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("total wall time %.1f s\n", seconds);
    return bench::exitStatus("canopy_lighting_error", true);
}
