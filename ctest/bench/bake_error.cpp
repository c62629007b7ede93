// canopy_bake_error: the bake's error against run time (issue 3). Bakes the default procedural tree
// (foliage + trunk/branches) at a list of resolutions (and supersampling at some of them), and
// prints per row the relative L1 error over leaves of the visible area and of the Eq. 3 ambient
// term against a converged reference bake, the GPU time of the raster and count passes
// (timestamps, best of --reps), the wall time of one bake, and count / ID-copy.
// The reference is a GPU bake at face size --reference (default 8192 = 4 x 2048): the CPU ray
// caster would need ~10^9 rays for the same pixel density, far slower on lavapipe's host.
// With --growth L1,L2,...: one bake per leaf count at the first --sizes face, every count timed in
// every repetition (the first count rotating), for the report's bake_time_growth_10x_leaves:
//   growth_bake leaves=N face=F gpu_ms=.. wall_ms=.. bytes=..    (medians: raster + count, the submission)
//   growth leaves=N to=M face=F ratio=R ratio_min=.. ratio_max=.. ratio_pairs=..   (GPU time M / N)
// Not a test; bake_smoke runs it tiny and checks the form of its lines. Results: docs/bake.md.
#include <canopy/ambient.h>
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>
#include <canopy/scene.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"

namespace {

using namespace canopy;

struct BakeRun {
    std::vector<uint32_t> counts;   // 2 per leaf
    double texelArea = 0;
    double rasterMs = 0, countMs = 0, copyMs = 0, wallMs = 0;   // best of the repetitions
    std::vector<double> countRepMs, copyRepMs;                     // each repetition's, paired (same submission)
    unsigned long long memoryBytes = 0;   // bakeAllocatedMemory total (Canopy's MemoryReport)
};

struct BakeDeleter {
    void operator()(Bake* b) const { destroyBake(b); }
};

using BakePtr = std::unique_ptr<Bake, BakeDeleter>;

BakePtr makeBake(Context* context, const scene::CanopyGeometry& geometry, uint32_t resolution, uint32_t supersample) {
    BakeDesc desc;
    desc.geometry = geometry.geometry();
    desc.masks = geometry.masks();
    desc.resolution = resolution;
    desc.supersample = supersample;
    Bake* raw = nullptr;
    if (createBake(context, desc, &raw) != Result::Success) {
        std::fprintf(stderr, "canopy_bake_error: createBake N=%u s=%u failed\n", resolution, supersample);
        return nullptr;
    }
    return BakePtr(raw);
}

bool runBake(host::VulkanHost& host, Context* context, const scene::CanopyGeometry& geometry, uint32_t resolution,
             uint32_t supersample, uint32_t reps, bool withCopy, BakeRun* out) {
    const auto t0 = std::chrono::steady_clock::now();
    BakePtr bake = makeBake(context, geometry, resolution, supersample);
    if (!bake) return false;
    out->rasterMs = out->countMs = out->copyMs = 1e300;
    for (uint32_t rep = 0; rep < std::max(reps, 1u); ++rep) {
        Result recorded = Result::Success;
        if (host.submitAndWait([&](VkCommandBuffer cmd) {
                recorded = recordBake(bake.get(), cmd);
                if (recorded == Result::Success && withCopy) recorded = recordBakeIdCopy(bake.get(), cmd);
            }) != VK_SUCCESS ||
            recorded != Result::Success) {
            std::fprintf(stderr, "canopy_bake_error: bake N=%u s=%u failed\n", resolution, supersample);
            return false;
        }
        if (rep == 0) {
            out->counts.resize(2 * size_t(geometry.leafCount));
            readBakeCounts(bake.get(), out->counts.data(), out->counts.size());
            out->wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        }
        double raster = 0, count = 0, copy = 0;
        readBakeTimings(bake.get(), &raster, &count);
        if (withCopy) readBakeIdCopyTiming(bake.get(), &copy);
        out->rasterMs = std::min(out->rasterMs, raster * 1e-6);
        out->countMs = std::min(out->countMs, count * 1e-6);
        out->copyMs = std::min(out->copyMs, copy * 1e-6);
        // The first repetition is the warm-up of the pairs (first touches of the readback and copy
        // buffers); the best-of figures above keep it.
        if (rep == 0 && reps > 1) continue;
        out->countRepMs.push_back(count * 1e-6);
        out->copyRepMs.push_back(copy * 1e-6);
    }
    out->texelArea = bakeFraming(bake.get()).texelArea;
    // What Canopy allocated for this bake (MemoryReport), after the records: `canopy report`'s growth table.
    MemoryReport memory{};
    if (bakeAllocatedMemory(bake.get(), &memory) == Result::Success) out->memoryBytes = memory.totalBytes;
    return true;
}

std::vector<LeafSample> leafSamples(const scene::Scene& scene, const scene::CanopyGeometry& g, const std::vector<uint32_t>& counts) {
    std::vector<LeafSample> samples(g.leafCount);
    for (LeafSample& s : samples) s.normal = glm::dvec3(0.0);   // summed below
    for (const scene::Primitive& prim : scene.primitives) {
        if (prim.surface != scene::SurfaceClass::Foliage) continue;
        for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
            const uint32_t id = prim.leafIds[prim.indices[t]];
            if (id == 0 || id > g.leafCount) continue;
            const glm::dvec3 a(prim.positions[prim.indices[t]]), b(prim.positions[prim.indices[t + 1]]),
                c(prim.positions[prim.indices[t + 2]]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            samples[id - 1].normal += 0.5 * cross;
            samples[id - 1].area += 0.5 * glm::length(cross);
        }
    }
    for (uint32_t l = 0; l < g.leafCount; ++l) {
        samples[l].visibleFront = counts[2 * l];
        samples[l].visibleBack = counts[2 * l + 1];
        samples[l].transparency = scene.leaves[l].transparency;
    }
    return samples;
}

std::vector<AmbientTerm> ambient(const std::vector<LeafSample>& samples, double texelArea, Normalisation norm) {
    AmbientParams p;
    p.normalisation = norm;
    std::vector<AmbientTerm> terms;
    std::string error;
    computeAmbient(p, Environment::constant(glm::dvec3(1.0)), samples, texelArea, &terms, &error);
    return terms;
}

// Relative L1 over leaves and sides: sum |x - ref| / sum |ref|.
double relativeL1(const std::vector<double>& x, const std::vector<double>& ref) {
    double num = 0, den = 0;
    for (size_t i = 0; i < ref.size(); ++i) num += std::abs(x[i] - ref[i]), den += std::abs(ref[i]);
    return den > 0 ? num / den : 0.0;
}

std::vector<double> areas(const BakeRun& r) {
    std::vector<double> a(r.counts.size());
    for (size_t i = 0; i < a.size(); ++i) a[i] = r.counts[i] * r.texelArea;
    return a;
}

std::vector<double> frontBack(const std::vector<AmbientTerm>& terms) {
    std::vector<double> v;
    for (const AmbientTerm& t : terms) v.push_back(t.front.x), v.push_back(t.back.x);
    return v;
}

void printStats(const char* label, std::vector<double> v) {
    double mean = 0;
    for (double x : v) mean += x / double(v.size());
    std::printf("normalisation %s mean=%.4f p10=%.4f p50=%.4f p90=%.4f\n", label, mean, bench::percentile(v, 0.1),
                bench::percentile(v, 0.5), bench::percentile(v, 0.9));
}

// --growth: one tree and bake per leaf count, all timed in every repetition (see the header).
bool runGrowth(host::VulkanHost& host, Context* context, const std::vector<uint32_t>& leafCounts, uint32_t face,
               uint32_t reps) {
    struct Entry {
        scene::CanopyGeometry geometry;
        BakePtr bake;
        std::vector<double> gpuMs, wallMs;  // raster + count, and the whole submission, per repetition
        unsigned long long bytes = 0;
    };
    std::vector<Entry> entries(leafCounts.size());
    for (size_t i = 0; i < entries.size(); ++i) {
        scene::ProceduralTreeParams params;
        params.leafCount = leafCounts[i];
        entries[i].geometry = scene::buildCanopyGeometry(scene::makeProceduralTree(params), /*includeOccluders*/ true);
        entries[i].bake = makeBake(context, entries[i].geometry, face, 1);
        if (!entries[i].bake) return false;
        MemoryReport memory{};
        if (bakeAllocatedMemory(entries[i].bake.get(), &memory) == Result::Success) entries[i].bytes = memory.totalBytes;
    }
    // One untimed round first (first records pay for uploads), then every count in each repetition.
    const size_t n = entries.size();
    for (uint32_t rep = 0; rep <= std::max(reps, 1u); ++rep)
        for (size_t k = 0; k < n; ++k) {
            Entry& e = entries[(k + rep) % n];
            Result recorded = Result::Success;
            const auto t0 = std::chrono::steady_clock::now();
            if (host.submitAndWait([&](VkCommandBuffer cmd) { recorded = recordBake(e.bake.get(), cmd); }) != VK_SUCCESS ||
                recorded != Result::Success)
                return std::fprintf(stderr, "canopy_bake_error: growth bake failed\n"), false;
            double raster = 0, count = 0;
            readBakeTimings(e.bake.get(), &raster, &count);
            if (rep == 0) continue;
            e.gpuMs.push_back((raster + count) * 1e-6);
            e.wallMs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        }
    for (size_t c = 0; c < n; ++c)
        std::printf("growth_bake leaves=%u face=%u gpu_ms=%.3f wall_ms=%.3f bytes=%llu\n", entries[c].geometry.leafCount, face,
                    bench::median(entries[c].gpuMs), bench::median(entries[c].wallMs), entries[c].bytes);
    for (size_t c = 1; c < n; ++c)
        std::printf("growth leaves=%u to=%u face=%u %s\n", entries[c - 1].geometry.leafCount, entries[c].geometry.leafCount, face,
                    bench::pairedFields("ratio", bench::pairedRatios(entries[c].gpuMs, entries[c - 1].gpuMs)).c_str());
    std::fflush(stdout);
    return true;
}

struct Options {
    uint32_t leaves = 4000, reps = 3, referenceFace = 8192;
    std::vector<uint32_t> sizes{64, 128, 256, 512, 1024, 2048}, supersampleAt{256, 1024}, growth;
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"the bake's error against its run time, per face size (docs/bake.md)", "canopy_bake_error"};
    bench::addUint(app, "--leaves", &o->leaves, 1, 0xFFFFFFFFu, "leaves of the default tree (trunk and branches included)");
    bench::addUint(app, "--reps", &o->reps, 0, 0xFFFFFFFFu, "timed repetitions per face size");
    bench::addUint(app, "--reference", &o->referenceFace, 16, 8192, "the reference bake's face size");
    bench::addList(app, "--sizes", &o->sizes, 16, 4096, "face sizes N");
    bench::addList(app, "--supersample-at", &o->supersampleAt, 0, 0xFFFFFFFFu, "face sizes also baked with 2x supersampling");
    bench::addList(app, "--growth", &o->growth, 1, 2000000, "leaf counts: the bake time per count, paired decades")
        ->check([](const std::string& text) {
            return text.find(',') == std::string::npos ? std::string("needs two leaf counts or more") : std::string();
        });
    return bench::parseCommandLine(app, argc, argv);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    const uint32_t leaves = o.leaves, reps = o.reps, referenceFace = o.referenceFace;
    const std::vector<uint32_t>&sizes = o.sizes, &supersampleAt = o.supersampleAt, &growth = o.growth;

    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;
    if (!growth.empty())
        return runGrowth(*host, context.get(), growth, sizes.front(), reps) ? bench::exitStatus("canopy_bake_error", true) : 1;

    scene::ProceduralTreeParams params;
    params.leafCount = leaves;
    const scene::Scene tree = scene::makeProceduralTree(params);
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(tree, /*includeOccluders*/ true);

    // Reference: the largest face size allowed by a resolution <= 4096 times a supersample factor.
    const uint32_t refResolution = std::min(referenceFace, 4096u);
    const uint32_t refSupersample = std::max(1u, referenceFace / refResolution);
    BakeRun reference;
    if (!runBake(*host, context.get(), geometry, refResolution, refSupersample, 1, false, &reference)) return 1;
    const std::vector<LeafSample> refSamples = leafSamples(tree, geometry, reference.counts);
    const std::vector<double> refArea = areas(reference);
    const std::vector<double> refAmbient = frontBack(ambient(refSamples, reference.texelArea, Normalisation::PerLeaf));
    std::printf("reference leaves=%u face=%u (N=%u s=%u) wall_ms=%.1f\n", geometry.leafCount, refResolution * refSupersample,
                refResolution, refSupersample, reference.wallMs);

    struct Config {
        uint32_t n, s;
    };
    std::vector<Config> configs;
    for (uint32_t n : sizes) {
        configs.push_back({n, 1});
        if (std::find(supersampleAt.begin(), supersampleAt.end(), n) != supersampleAt.end()) configs.push_back({n, 2});
    }
    bench::PairedRatios lastRatio;
    for (const Config& c : configs) {
        BakeRun run;
        if (!runBake(*host, context.get(), geometry, c.n, c.s, reps, true, &run)) return 1;
        const std::vector<LeafSample> samples = leafSamples(tree, geometry, run.counts);
        const double areaError = relativeL1(areas(run), refArea);
        const double ambientError = relativeL1(frontBack(ambient(samples, run.texelArea, Normalisation::PerLeaf)), refAmbient);
        // The count pass and the ID copy run in the same submission, back to back: each repetition is a pair.
        lastRatio = bench::pairedRatios(run.countRepMs, run.copyRepMs);
        std::printf("bake N=%u s=%u face=%u area_l1=%.5f ambient_l1=%.5f raster_ms=%.3f count_ms=%.3f copy_ms=%.3f "
                    "%s wall_ms=%.1f\n",
                    c.n, c.s, c.n * c.s, areaError, ambientError, run.rasterMs, run.countMs, run.copyMs,
                    bench::pairedFields("count_vs_copy", lastRatio).c_str(), run.wallMs);
        std::printf("bake_memory N=%u s=%u face=%u bytes=%llu\n", c.n, c.s, c.n * c.s, run.memoryBytes);
        if (&c == &configs.back()) {
            // Normalisation difference on the same counts.
            printStats("per-leaf", frontBack(ambient(samples, run.texelArea, Normalisation::PerLeaf)));
            printStats("paper", frontBack(ambient(samples, run.texelArea, Normalisation::Paper)));
        }
    }
    std::printf("bake_count_vs_copy: %s\n", bench::pairedText(lastRatio).c_str());
    return bench::exitStatus("canopy_bake_error", true);
}
