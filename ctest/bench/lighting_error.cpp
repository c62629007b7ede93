// canopy_lighting_error: how far the two self-shadow models of glsl/canopy_lighting.glsl are from
// the exact answer, on the procedural default tree.
//
// For a light direction, Canopy's light pass renders the map on the GPU; a compute shader that
// includes canopy_lighting.glsl (the shipped functions) evaluates, at sample points on the leaves
// (every leaf's centre plus --points-per-leaf random points on it), Eq. 4 as the paper writes it and
// the transmittance model, reading the texel the point falls in. On the CPU, the independent ray
// caster (ctest/reference/ray_cast.h) gives the exact leaves between the light and each point and
// the exact transmittance prod(alpha_i) over them. Reported per model and map size:
//   leaves in front:  Eq. 4 -> Nc * f (Nc = the map's count, as Eq. 4 reads it),
//                     transmittance -> W * f / (1 - alpha) (the leaf count the model assumes),
//   light:            Eq. 4's L = alpha * Nc * (1 - f) and T, both against exact prod(alpha_i),
// as mean absolute error, RMS and 95th percentile of the absolute error.
// Receivers (sect. 3.3): a grid on the ground plane y = 0 under the crown's shadow and random points
// on the trunk and branches (inside the crown, where the partial depth fraction matters) get
// canopyReceiverVisibility with the scene's mean leaf transparency, against the exact transmittance
// prod(alpha_i) over every leaf on the ray from the point to the light:
//   map=<n> receivers=<ground|wood> points=<n> shadowed=<n> visibility_mae=.. visibility_rms=.. visibility_p95=.. exact_mean=..
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"
#include "gpu_helpers.h"
#include "lighting_error_comp.h"
#include "ray_cast.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t leaves = 0;  // 0 = the default tree
    std::vector<uint32_t> sizes{256, 512, 1024, 2048};
    uint32_t pointsPerLeaf = 2;  // random points per leaf, besides its centre
    uint32_t woodPoints = 2000;  // random receiver points on the trunk and branches
    uint32_t reps = 5;
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
    bool markdown = false;
};

bool parseArgs(int argc, char** argv, Options* o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool hasValue = i + 1 < argc;
        auto needValue = [&]() {
            if (!hasValue) std::fprintf(stderr, "error: %s needs a value\n", a.c_str());
            return hasValue;
        };
        if (a == "--help" || a == "-h") {
            std::printf(
                "usage: canopy_lighting_error [--leaves N] [--sizes 256,512,1024,2048] [--points-per-leaf 2]\n"
                "                             [--wood-points 2000] [--reps 5] [--light x,y,z] [--markdown]\n");
            std::exit(0);
        } else if (a == "--leaves") {
            if (!needValue() || !bench::parseUint(argv[++i], "--leaves", &o->leaves)) return false;
        } else if (a == "--sizes") {
            if (!needValue() || !bench::parseList(argv[++i], "--sizes", &o->sizes)) return false;
            for (uint32_t s : o->sizes)
                if (s < 8 || s > 4096) {
                    std::fprintf(stderr, "error: --sizes: %u is outside 8..4096\n", s);
                    return false;
                }
        } else if (a == "--points-per-leaf") {
            if (!needValue() || !bench::parseUint(argv[++i], "--points-per-leaf", &o->pointsPerLeaf)) return false;
            if (o->pointsPerLeaf > 64) {
                std::fprintf(stderr, "error: --points-per-leaf: %u is above 64\n", o->pointsPerLeaf);
                return false;
            }
        } else if (a == "--wood-points") {
            if (!needValue() || !bench::parseUint(argv[++i], "--wood-points", &o->woodPoints)) return false;
            if (o->woodPoints > 1000000) {
                std::fprintf(stderr, "error: --wood-points: %u is above 1000000\n", o->woodPoints);
                return false;
            }
        } else if (a == "--reps") {
            if (!needValue() || !bench::parseUint(argv[++i], "--reps", &o->reps)) return false;
            if (o->reps < 1) {
                std::fprintf(stderr, "error: --reps must be >= 1\n");
                return false;
            }
        } else if (a == "--light") {
            if (!needValue() || !bench::parseVec3(argv[++i], "--light", o->light)) return false;
        } else if (a == "--markdown") {
            o->markdown = true;
        } else {
            std::fprintf(stderr, "error: unknown argument '%s' (see --help)\n", a.c_str());
            return false;
        }
    }
    return true;
}

struct SamplePoint {
    glm::dvec3 position;
    uint32_t leafId;    // 0 for a receiver point (no own leaf to exclude)
    double alpha;       // this leaf's transparency (receivers: the scene's mean)
    uint32_t exactLeaves = 0;
    double exactTransmittance = 1.0;
};

// A fixed LCG: the same sample points on every run and platform.
struct FixedRandom {
    uint64_t state;
    double uniform() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * (1.0 / 9007199254740992.0);
    }
    // Index into `areas` with probability proportional to the area (total = their sum).
    size_t pickByArea(const std::vector<double>& areas, double total) {
        double pick = uniform() * total;
        size_t which = 0;
        while (which + 1 < areas.size() && pick > areas[which]) pick -= areas[which++];
        return which;
    }
    // A uniformly distributed point on the triangle.
    glm::dvec3 pointOnTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
        double u = uniform(), v = uniform();
        if (u + v > 1) u = 1 - u, v = 1 - v;
        return a + u * (b - a) + v * (c - a);
    }
};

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
        glm::dvec3 centroid(0);
        for (uint32_t t : tris) {
            const glm::dvec3 a = vertex(g.indices[3 * t]), b = vertex(g.indices[3 * t + 1]), c = vertex(g.indices[3 * t + 2]);
            const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
            areas.push_back(area);
            total += area;
            centroid += area * (a + b + c) / 3.0;
        }
        if (!(total > 0)) continue;
        const double alpha = g.leafTransparency[leaf - 1];
        points.push_back({centroid / total, leaf, alpha});
        for (uint32_t k = 0; k < extra; ++k) {
            const uint32_t t = tris[random.pickByArea(areas, total)];
            const glm::dvec3 a = vertex(g.indices[3 * t]), b = vertex(g.indices[3 * t + 1]), c = vertex(g.indices[3 * t + 2]);
            points.push_back({random.pointOnTriangle(a, b, c), leaf, alpha});
        }
    }
    return points;
}

// Receiver points. Ground: a kGroundGrid^2 grid on y = 0 over the rectangle the crown's bounding box
// shades along the light. Wood: `count` area-weighted random points on the scene's occluders
// (trunk, branches), lifted 1e-4 along the face normal.
constexpr uint32_t kGroundGrid = 64;
std::vector<SamplePoint> groundPoints(const scene::CanopyGeometry& g, const glm::dvec3& lightDirection, double sceneAlpha) {
    std::vector<SamplePoint> out;
    if (!(std::abs(lightDirection.y) > 1e-6) || g.positions.empty()) return out;
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    for (size_t v = 0; v + 2 < g.positions.size(); v += 3) {
        const glm::dvec3 p(g.positions[v], g.positions[v + 1], g.positions[v + 2]);
        const glm::dvec3 q = p - lightDirection * (p.y / lightDirection.y);  // along the light down to y = 0
        lo = glm::min(lo, glm::dvec2(q.x, q.z));
        hi = glm::max(hi, glm::dvec2(q.x, q.z));
    }
    for (uint32_t j = 0; j < kGroundGrid; ++j)
        for (uint32_t i = 0; i < kGroundGrid; ++i) {
            const double x = lo.x + (hi.x - lo.x) * (i + 0.5) / kGroundGrid, z = lo.y + (hi.y - lo.y) * (j + 0.5) / kGroundGrid;
            out.push_back({glm::dvec3(x, 0.0, z), 0u, sceneAlpha});
        }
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
        out.push_back({random.pointOnTriangle(t.a, t.b, t.c) + 1e-4 * n, 0u, sceneAlpha});
    }
    return out;
}

// Exact leaves between the light and each point (distinct leaf ids hit by the ray from the point
// towards the light, its own leaf excluded) with the reference ray caster; a uniform grid over
// the plane across the light only narrows the triangles each ray is tested against.
void exactCounts(const scene::CanopyGeometry& g, const glm::dvec3& lightDirection, std::vector<SamplePoint>* points) {
    const std::vector<reference::Triangle> tris = reference::trianglesFrom(g.positions, g.indices, g.leafIds);
    const glm::dvec3 helper = std::abs(lightDirection.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 ax = glm::normalize(glm::cross(helper, lightDirection)), ay = glm::cross(lightDirection, ax);
    auto project = [&](const glm::dvec3& p) { return glm::dvec2(glm::dot(p, ax), glm::dot(p, ay)); };
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    for (const auto& t : tris)
        for (const glm::dvec3* p : {&t.a, &t.b, &t.c}) {
            lo = glm::min(lo, project(*p));
            hi = glm::max(hi, project(*p));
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
    const glm::dvec3 towardsLight = -lightDirection;
    std::vector<uint32_t> seen;
    for (SamplePoint& p : *points) {
        const glm::dvec2 q = project(p.position);
        const auto& candidates = grid[cellOf(q.y, 1) * kGrid + cellOf(q.x, 0)];
        seen.clear();
        for (uint32_t i : candidates) {
            if (tris[i].leafId == p.leafId) continue;
            reference::Hit hit;
            if (!reference::intersect(p.position, towardsLight, tris[i], &hit) || !(hit.t > 1e-9)) continue;
            if (std::find(seen.begin(), seen.end(), tris[i].leafId) == seen.end()) seen.push_back(tris[i].leafId);
        }
        p.exactLeaves = uint32_t(seen.size());
        p.exactTransmittance = 1.0;
        for (uint32_t id : seen) p.exactTransmittance *= g.leafTransparency[id - 1];
    }
}

// The compute evaluator: points in, (Eq4, T, count, f) + (Zn, Zf, Zx, empty) + (receiver visibility)
// out per point.
class Evaluator {
public:
    Evaluator(host::VulkanHost& h, const std::vector<SamplePoint>& points)
        : host_(h),
          count_(uint32_t(points.size())),
          kernel_(h, lighting_error_comp, sizeof lighting_error_comp, /*storageBuffers=*/2, /*sampledImage=*/true,
                  sizeof(Push)) {
        pointBuffer_ = h.createBuffer(points.size() * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        resultBuffer_ = h.createBuffer(points.size() * 48, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        float* dst = static_cast<float*>(pointBuffer_.mapped);
        for (size_t i = 0; i < points.size(); ++i) {
            dst[4 * i + 0] = float(points[i].position.x);
            dst[4 * i + 1] = float(points[i].position.y);
            dst[4 * i + 2] = float(points[i].position.z);
            dst[4 * i + 3] = float(points[i].alpha);
        }
    }
    ~Evaluator() {
        host_.destroy(pointBuffer_);
        host_.destroy(resultBuffer_);
    }

    // Points the set at the current light map (its handles change with resizeLightMap).
    void bind(const LightMapInfo& info, float sceneAlpha) {
        const VkDescriptorImageInfo image{info.sampler, info.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        kernel_.bind({pointBuffer_.buffer, resultBuffer_.buffer}, &image);
        std::memcpy(push_.m, info.worldToLight, sizeof push_.m);
        push_.count[0] = count_;
        push_.receivers[0] = sceneAlpha;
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
    Push push_{};
};

struct ErrorStats {
    double mae = 0, rms = 0, p95 = 0;
};
ErrorStats statsOf(const std::vector<double>& absErrors) {
    ErrorStats s;
    if (absErrors.empty()) return s;
    for (double e : absErrors) {
        s.mae += e;
        s.rms += e * e;
    }
    s.mae /= double(absErrors.size());
    s.rms = std::sqrt(s.rms / double(absErrors.size()));
    s.p95 = bench::percentile(absErrors, 0.95);
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    if (!parseArgs(argc, argv, &options)) return 2;
    const auto start = std::chrono::steady_clock::now();

    std::string error;
    std::unique_ptr<host::VulkanHost> host = bench::makeHost(&error);
    if (!host) {
        std::printf("CANOPY_NO_DEVICE: %s\n", error.c_str());
        return 0;
    }
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;

    const bench::Foliage foliage = bench::makeTree(options.leaves);
    const glm::dvec3 lightDirection = glm::normalize(glm::dvec3(options.light[0], options.light[1], options.light[2]));
    std::vector<SamplePoint> points = samplePoints(foliage.geometry, options.pointsPerLeaf);
    const size_t leafPoints = points.size();
    // The receiver term's representative transparency: the scene's mean, as the sample renderer uses.
    double sceneAlpha = 0;
    for (float t : foliage.geometry.leafTransparency) sceneAlpha += t;
    sceneAlpha /= double(std::max<size_t>(foliage.geometry.leafTransparency.size(), 1));
    const std::vector<SamplePoint> ground = groundPoints(foliage.geometry, lightDirection, sceneAlpha);
    const std::vector<SamplePoint> wood = woodPoints(foliage.scene, options.woodPoints, sceneAlpha);
    points.insert(points.end(), ground.begin(), ground.end());
    points.insert(points.end(), wood.begin(), wood.end());
    const size_t groundEnd = leafPoints + ground.size();
    exactCounts(foliage.geometry, lightDirection, &points);
    double meanExact = 0, meanT = 0;
    uint32_t maxExact = 0;
    for (size_t i = 0; i < leafPoints; ++i) {
        const SamplePoint& p = points[i];
        meanExact += p.exactLeaves;
        meanT += p.exactTransmittance;
        maxExact = std::max(maxExact, p.exactLeaves);
    }
    meanExact /= double(std::max<size_t>(leafPoints, 1));
    meanT /= double(std::max<size_t>(leafPoints, 1));
    std::printf("device: %s\n", host->deviceDescription().c_str());
    std::printf("tree leaves=%u triangles=%u light=(%g, %g, %g) samples=%zu (centre + %u random per leaf)\n",
                foliage.leafCount, foliage.triangleCount, lightDirection.x, lightDirection.y, lightDirection.z,
                leafPoints, options.pointsPerLeaf);
    std::printf("receiver_points ground=%zu ground_grid=%ux%u wood=%zu scene_alpha=%.3f (ground: y = 0 under the crown; wood: "
                "trunk and branches)\n",
                ground.size(), kGroundGrid, kGroundGrid, wood.size(), sceneAlpha);
    std::printf("exact: mean leaves in front %.3f (max %u), mean transmittance %.4f\n", meanExact, maxExact, meanT);

    LightPassDesc desc;
    desc.geometry = foliage.geometry.geometry();
    desc.masks = foliage.geometry.masks();
    desc.width = desc.height = options.sizes.front();
    LightPass* rawPass = nullptr;
    if (createLightPass(context.get(), desc, &rawPass) != Result::Success) {
        std::fprintf(stderr, "error: createLightPass failed\n");
        return 1;
    }
    bench::LightPassPtr pass(rawPass);
    DirectionalLight light;
    std::memcpy(light.direction, options.light, sizeof light.direction);
    if (setLight(pass.get(), light) != Result::Success) return 1;

    const ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                              VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    struct Row {
        uint32_t size;
        double ms;
        ErrorStats leaves[2], light[2];
        uint32_t empty;
    };
    std::vector<Row> rows;
    {
        Evaluator evaluator(*host, points);
        for (uint32_t size : options.sizes) {
            if (resizeLightMap(pass.get(), size, size) != Result::Success) return 1;
            evaluator.bind(lightMapInfo(pass.get()), float(sceneAlpha));
            std::vector<double> times;
            // The first submission pays the JIT: one untimed, then reps timed; the last one evaluates.
            for (uint32_t rep = 0; rep <= options.reps; ++rep) {
                Result r = Result::Success;
                const bool last = rep == options.reps;
                if (host->submitAndWait([&](VkCommandBuffer cmd) {
                        r = recordLightPass(pass.get(), cmd, consumer);
                        if (last) evaluator.record(cmd);
                    }) != VK_SUCCESS ||
                    r != Result::Success) {
                    std::fprintf(stderr, "error: light pass submission failed at map %u\n", size);
                    return 1;
                }
                double ns = 0;
                if (readLightPassTiming(pass.get(), &ns) != Result::Success) return 1;
                if (rep > 0) times.push_back(ns);
            }
            const float* res = evaluator.results();
            std::vector<double> leafErr[2], lightErr[2];
            uint32_t empty = 0;
            for (size_t i = 0; i < leafPoints; ++i) {
                const double eq4 = res[12 * i + 0], T = res[12 * i + 1], W = res[12 * i + 2], f = res[12 * i + 3];
                empty += res[12 * i + 7] > 0.5f ? 1u : 0u;
                const SamplePoint& p = points[i];
                const double opacity = 1.0 - p.alpha;
                const double eq4Leaves = W * f;  // Eq. 4's Nc is the map's count
                const double tLeaves = opacity > 0 ? W * f / opacity : 0.0;
                leafErr[0].push_back(std::abs(eq4Leaves - p.exactLeaves));
                leafErr[1].push_back(std::abs(tLeaves - p.exactLeaves));
                lightErr[0].push_back(std::abs(eq4 - p.exactTransmittance));
                lightErr[1].push_back(std::abs(T - p.exactTransmittance));
            }
            // Receivers: visibility against the exact transmittance, ground and wood apart.
            for (int set = 0; set < 2; ++set) {
                const size_t begin = set == 0 ? leafPoints : groundEnd, end = set == 0 ? groundEnd : points.size();
                std::vector<double> errors;
                uint32_t shadowed = 0;
                double exactMean = 0;
                for (size_t i = begin; i < end; ++i) {
                    const double exact = points[i].exactTransmittance;
                    errors.push_back(std::abs(double(res[12 * i + 8]) - exact));
                    shadowed += exact < 1.0 ? 1u : 0u;
                    exactMean += exact;
                }
                const ErrorStats e = statsOf(errors);
                std::printf("map=%u receivers=%s points=%zu shadowed=%u visibility_mae=%.4f visibility_rms=%.4f "
                            "visibility_p95=%.4f exact_mean=%.4f\n",
                            size, set == 0 ? "ground" : "wood", end - begin, shadowed, e.mae, e.rms, e.p95,
                            end > begin ? exactMean / double(end - begin) : 0.0);
            }
            Row row{size, bench::median(times) * 1e-6, {}, {}, empty};
            for (int m = 0; m < 2; ++m) {
                row.leaves[m] = statsOf(leafErr[m]);
                row.light[m] = statsOf(lightErr[m]);
            }
            rows.push_back(row);
            for (int m = 0; m < 2; ++m)
                std::printf("map=%u light_pass_ms=%.3f model=%s leaves_mae=%.3f leaves_rms=%.3f leaves_p95=%.3f "
                            "light_mae=%.4f light_rms=%.4f light_p95=%.4f\n",
                            size, row.ms, m == 0 ? "eq4" : "transmittance", row.leaves[m].mae, row.leaves[m].rms,
                            row.leaves[m].p95, row.light[m].mae, row.light[m].rms, row.light[m].p95);
            std::printf("map=%u samples_on_empty_texels=%u\n", size, empty);
            std::fflush(stdout);
        }
    }
    if (options.markdown) {
        std::printf("\n| map | light pass (ms) | model | leaves in front: MAE | RMS | p95 | light: MAE | RMS | p95 |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|\n");
        for (const Row& r : rows)
            for (int m = 0; m < 2; ++m)
                std::printf("| %u | %.3f | %s | %.3f | %.3f | %.3f | %.4f | %.4f | %.4f |\n", r.size, r.ms,
                            m == 0 ? "Eq. 4 (paper)" : "transmittance", r.leaves[m].mae, r.leaves[m].rms,
                            r.leaves[m].p95, r.light[m].mae, r.light[m].rms, r.light[m].p95);
    }
    pass.reset();
    context.reset();
    host.reset();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("total wall time %.1f s\n", seconds);
    const int errors = bench::validationErrors();
    if (errors > 0) std::fprintf(stderr, "error: %d validation error(s)\n", errors);
    return errors > 0 ? 1 : 0;
}
