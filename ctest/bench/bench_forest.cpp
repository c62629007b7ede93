// canopy_bench_forest: the instanced light pass on a forest of one tree asset (the procedural
// default tree, --leaves per tree) planted on a square grid (--spacing metres apart, random yaw and
// scale; the first N trees are the N cells nearest the origin, so a larger count adds trees further
// out), seen by a fixed camera standing in the middle of it, lit by --light.
//
// Default mode, for each instance count of --instances (the grid grows with the count; the camera
// stays): the light pass's GPU time (timestamps around its renderings; the median over --reps
// repetitions after --warmup, every count timed back to back in each repetition so growth ratios
// are paired), the instances each cascade drew after culling, and the memory: geometry bytes (the
// mesh, plus the pass without its per-instance ring), per-instance bytes and the maps.
//   forest_time instances=<n> map=<n> cascades=<n> light_pass_ms=<ms> record_ms=<ms> drawn=<a>/<b>/<c>
//     (record_ms: CPU time of recordLightPassFrame: validation, culling, the ring writes)
//   forest_growth instances=<n> to=<m> ratio=<r>
//   forest_memory instances=<n> geometry_bytes=<n> instance_bytes=<n> map_bytes=<n>
//   forest_geometry_bytes_growth instances=<n> to=<m> ratio=<r>
//
// --crowns: what several crowns on one light ray do to the self-shadowing estimate. At sample points
// on the leaves of the trees nearest the camera (leaf centres), the shipped shading include
// (glsl/canopy_cascades.glsl, evaluated on the GPU by ctest/glsl/cascade_eval.comp) gives the
// transmittance; the reference ray caster (ctest/reference/instanced_scene.h) gives the exact
// product of leaf transparencies to the light. Three maps, same points:
//   alone:  the tree's own map fitted to it (the single-tree API's fit), exact through its own leaves;
//   own:    the forest's cascades (same camera, same texels) drawing only the sample's tree, exact
//           through its own leaves: the single-tree estimate at the cascade's resolution;
//   forest: the cascades drawing every tree, exact through every tree.
//   crowns trees=<n> points=<n> map=<n> alone_mae=.. own_mae=.. forest_mae=.. forest_vs_own=..
//          exact_mean_own=.. exact_mean_forest=.. receivers_mae=..
//   crowns_depth trees=<n> own_leaves_mae=.. own_leaves_bias=.. forest_leaves_mae=.. forest_leaves_bias=..
//                own_p95=.. forest_p95=..
//   (the same in leaves in front, n = log T / log alpha: mean |error| and mean signed error; then
//   the 95th percentile of the transmittance error)
// (receivers: a grid on the ground y = 0 among the sampled trees, canopyCascadeReceiverVisibility
// with the tree's transparency against the exact transmittance.)
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bench_common.h"
#include "forest_view.h"
#include "gpu_helpers.h"
#include "instanced_scene.h"

using namespace canopy;
using reference::Transform34;

namespace {

struct Options {
    std::vector<uint32_t> instances{100, 1000, 10000};
    uint32_t leaves = 2000;
    uint32_t map = 1024;
    uint32_t cascades = 3;
    uint32_t reps = 5, warmup = 1;
    float spacing = 5.f;
    float shadowDistance = 60.f;
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
    bool crowns = false;
    uint32_t crownTrees = 3;  // sampled trees (nearest the camera)
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"light-pass time and memory against the instance count; crowns on one light ray (--crowns)",
                 "canopy_bench_forest"};
    bench::addList(app, "--instances", &o->instances, 1, 1000000, "instance counts");
    bench::addUint(app, "--leaves", &o->leaves, 1, 0xFFFFFFFFu, "leaves per tree");
    bench::addUint(app, "--map", &o->map, 8, 4096, "light-map size");
    bench::addUint(app, "--cascades", &o->cascades, 1, kMaxCascades, "cascades");
    bench::addUint(app, "--crown-trees", &o->crownTrees, 1, 0xFFFFFFFFu, "sampled trees, nearest the camera (--crowns)");
    bench::addUint(app, "--reps", &o->reps, 1, 0xFFFFFFFFu, "timed repetitions");
    bench::addUint(app, "--warmup", &o->warmup, 0, 0xFFFFFFFFu, "untimed repetitions first");
    bench::addFloat(app, "--spacing", &o->spacing, 0.1f, 1000.f, "tree spacing, m");
    bench::addFloat(app, "--shadow-distance", &o->shadowDistance, 1.f, 100000.f, "cascades' far distance, m");
    bench::addDirection(app, "--light", o->light, "light direction x,y,z");
    app.add_flag("--crowns", o->crowns, "the error several crowns on one light ray add");
    return bench::parseCommandLine(app, argc, argv);
}

test::FoliageMeshPtr makeMesh(Context* context, const bench::Foliage& tree) {
    FoliageMeshDesc desc;
    desc.arrays = tree.geometry.geometry();
    desc.masks = tree.geometry.masks();
    FoliageMesh* mesh = nullptr;
    if (createFoliageMesh(context, desc, &mesh) != Result::Success) {
        std::fprintf(stderr, "error: createFoliageMesh failed\n");
        return nullptr;
    }
    return test::FoliageMeshPtr(mesh);
}

test::LightPassPtr makePass(Context* context, const Options& o, uint32_t cascades, uint32_t maxInstances) {
    InstancedLightPassDesc desc;
    desc.width = desc.height = o.map;
    desc.cascadeCount = cascades;
    desc.maxInstances = maxInstances;
    LightPass* pass = nullptr;
    if (createInstancedLightPass(context, desc, &pass) != Result::Success) {
        std::fprintf(stderr, "error: createInstancedLightPass failed\n");
        return nullptr;
    }
    return test::LightPassPtr(pass);
}

LightPassFrame frameOf(const Options& o, const CascadeCamera* camera, const FoliageDraw* draw, const ImageState& consumer) {
    LightPassFrame frame;
    std::memcpy(frame.light.direction, o.light, sizeof o.light);
    frame.camera = camera;
    frame.draws = draw;
    frame.drawCount = 1;
    frame.consumer = consumer;
    return frame;
}

FoliageDraw drawOf(const FoliageMesh* mesh, const Transform34* transforms, uint32_t count) {
    FoliageDraw draw;
    draw.mesh = mesh;
    draw.instanceCount = count;
    draw.transforms = transforms->data();
    return draw;
}

const ImageState kShaderConsumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                 VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};

// One recorded, submitted and timed frame (GPU ns; *recordNs: the CPU time of the record call, the
// culling and the ring writes); -1 when anything failed.
double timeFrame(host::VulkanHost& host, LightPass* pass, const LightPassFrame& frame, double* recordNs) {
    return bench::submitAndTime(host, pass, [&](VkCommandBuffer cmd) {
        const auto start = std::chrono::steady_clock::now();
        const Result r = recordLightPassFrame(pass, cmd, frame);
        *recordNs = double(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count());
        return r;
    });
}

VkDeviceSize entryBytes(const MemoryReport& report, const char* name) {
    for (uint32_t i = 0; i < report.count; ++i)
        if (std::strcmp(report.entries[i].name, name) == 0) return report.entries[i].bytes;
    return 0;
}

// Geometry bytes: everything but the per-instance ring and the maps, at a capacity of `instances`.
void printMemory(Context* context, const bench::Foliage& tree, const Options& o, uint32_t instances, VkDeviceSize* geometry) {
    FoliageMeshDesc meshDesc;
    meshDesc.arrays = tree.geometry.geometry();
    meshDesc.masks = tree.geometry.masks();
    MemoryReport mesh{}, pass{};
    InstancedLightPassDesc passDesc;
    passDesc.width = passDesc.height = o.map;
    passDesc.cascadeCount = o.cascades;
    passDesc.maxInstances = instances;
    if (queryFoliageMeshMemory(context, meshDesc, &mesh) != Result::Success ||
        queryInstancedLightPassMemory(context, passDesc, &pass) != Result::Success) {
        *geometry = 0;
        return;
    }
    const VkDeviceSize ring = entryBytes(pass, "light_pass.instance_ring"), map = entryBytes(pass, "light_pass.light_map");
    *geometry = mesh.totalBytes + pass.totalBytes - ring - map;
    std::printf("forest_memory instances=%u geometry_bytes=%llu instance_bytes=%llu map_bytes=%llu\n", instances,
                static_cast<unsigned long long>(*geometry), static_cast<unsigned long long>(ring),
                static_cast<unsigned long long>(map));
}

int runTiming(host::VulkanHost& host, Context* context, const Options& o) {
    const bench::Foliage tree = bench::makeTree(o.leaves);
    test::FoliageMeshPtr mesh = makeMesh(context, tree);
    const uint32_t most = *std::max_element(o.instances.begin(), o.instances.end());
    test::LightPassPtr pass = makePass(context, o, o.cascades, most);
    if (!mesh || !pass) return 1;
    const std::vector<Transform34> forest = bench::plantForest(most, o.spacing, 7);
    const CascadeCamera camera = bench::forestCamera(o.shadowDistance);
    std::vector<std::vector<double>> ns(o.instances.size()), cpu(o.instances.size());
    std::vector<std::string> drawn(o.instances.size());
    for (uint32_t rep = 0; rep < o.warmup + o.reps; ++rep)
        for (size_t k = 0; k < o.instances.size(); ++k) {
            const size_t n = (k + rep) % o.instances.size();  // rotate the starting count
            const FoliageDraw draw = drawOf(mesh.get(), forest.data(), o.instances[n]);
            double record = 0.0;
            const double t = timeFrame(host, pass.get(), frameOf(o, &camera, &draw, kShaderConsumer), &record);
            if (t < 0) {
                std::fprintf(stderr, "error: the light pass failed for %u instances\n", o.instances[n]);
                return 1;
            }
            if (rep >= o.warmup) ns[n].push_back(t), cpu[n].push_back(record);
            const LightCascadesInfo info = lightCascadesInfo(pass.get());
            drawn[n].clear();
            for (uint32_t c = 0; c < info.cascadeCount; ++c)
                // Appended, not `"/" + std::to_string(...)` (GCC 12 -O3 -Wrestrict false positive, GCC bug 105329).
                (drawn[n] += c ? "/" : "") += std::to_string(info.cascades[c].instancesDrawn);
        }
    for (size_t n = 0; n < o.instances.size(); ++n)
        std::printf("forest_time instances=%u map=%u cascades=%u light_pass_ms=%.3f record_ms=%.3f drawn=%s\n", o.instances[n],
                    o.map, o.cascades, bench::median(ns[n]) * 1e-6, bench::median(cpu[n]) * 1e-6, drawn[n].c_str());
    for (size_t n = 1; n < o.instances.size(); ++n)
        std::printf("forest_growth instances=%u to=%u %s\n", o.instances[n - 1], o.instances[n],
                    bench::pairedFields("ratio", bench::pairedRatios(ns[n], ns[n - 1])).c_str());
    // The smallest count to the largest, paired in the same repetitions (the report's
    // forest_light_pass_growth_100x_instances when they are 100 and 10,000).
    if (o.instances.size() > 1)
        std::printf("forest_growth_span instances=%u to=%u %s\n", o.instances.front(), o.instances.back(),
                    bench::pairedFields("ratio", bench::pairedRatios(ns.back(), ns.front())).c_str());
    std::vector<VkDeviceSize> geometry(o.instances.size());
    for (size_t n = 0; n < o.instances.size(); ++n) printMemory(context, tree, o, o.instances[n], &geometry[n]);
    if (o.instances.size() > 1 && geometry.front() > 0)
        std::printf("forest_geometry_bytes_growth instances=%u to=%u ratio=%.3f\n", o.instances.front(), o.instances.back(),
                    double(geometry.back()) / double(geometry.front()));
    return 0;
}

}  // namespace

int runCrowns(host::VulkanHost& host, Context* context, const Options& o);

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    const int rc = [&] {  // the context goes before the validation count is read
        bench::ContextPtr context = bench::makeContext(*host);
        if (!context) return 1;
        return o.crowns ? runCrowns(*host, context.get(), o) : runTiming(*host, context.get(), o);
    }();
    return bench::exitStatus("canopy_bench_forest", true) != 0 ? 1 : rc;
}

// ---- --crowns ----
namespace {

struct Sample {
    glm::vec4 point;  // world xyz, alpha
    double exactOwn = 1.0, exactForest = 1.0;
};

// Leaf centres of the sampled trees (every `stride`-th leaf) and a ground grid among them.
std::vector<Sample> samplePoints(const bench::Foliage& tree, const std::vector<Transform34>& sampled, float alpha,
                                 uint32_t* leafSamples) {
    const scene::CanopyGeometry& g = tree.geometry;
    std::vector<Sample> out;
    const uint32_t stride = std::max(1u, g.leafCount / 400);
    for (const Transform34& t : sampled)
        for (size_t tri = 0; tri < g.indices.size(); tri += 6 * stride) {
            glm::dvec3 c(0.0);
            for (int k = 0; k < 6; ++k) {
                const uint32_t v = g.indices[tri + k];
                c += glm::dvec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]) / 6.0;
            }
            out.push_back({glm::vec4(glm::vec3(reference::transformPoint(t, c)), alpha)});
        }
    *leafSamples = uint32_t(out.size());
    for (const Transform34& t : sampled)
        for (int i = -4; i <= 4; ++i)
            for (int j = -4; j <= 4; ++j)
                out.push_back({glm::vec4(float(t[3] + 0.5 * i), 0.f, float(t[11] + 0.5 * j), alpha)});
    return out;
}

// canopy_cascades.glsl at the samples: results (cascade, blend, leaf T, receiver V) per point.
std::vector<glm::vec4> evaluate(host::VulkanHost& host, LightPass* pass, const std::vector<Sample>& samples) {
    std::vector<glm::vec4> points;
    for (const Sample& s : samples) points.push_back(s.point);
    return test::evaluateCascades(host, lightCascadesInfo(pass), points);
}

bool renderFrame(host::VulkanHost& host, LightPass* pass, const LightPassFrame& frame) {
    Result r = Result::VulkanError;
    return host.submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass, cmd, frame); }) == VK_SUCCESS &&
           r == Result::Success;
}

}  // namespace

int runCrowns(host::VulkanHost& host, Context* context, const Options& o) {
    const bench::Foliage tree = bench::makeTree(o.leaves);
    const float alpha = tree.geometry.leafTransparency.empty() ? 0.3f : tree.geometry.leafTransparency.front();
    test::FoliageMeshPtr mesh = makeMesh(context, tree);
    const uint32_t count = o.instances.back();
    test::LightPassPtr cascades = makePass(context, o, o.cascades, count), alone = makePass(context, o, 1, 1);
    if (!mesh || !cascades || !alone) return 1;
    const std::vector<Transform34> forest = bench::plantForest(count, o.spacing, 7);
    const CascadeCamera camera = bench::forestCamera(o.shadowDistance);
    // The sampled trees: the ones nearest the camera among those it sees (trunk in the view cone).
    const glm::dvec3 eye(camera.position[0], camera.position[1], camera.position[2]);
    const glm::dvec3 forward(camera.forward[0], camera.forward[1], camera.forward[2]);
    std::vector<Transform34> sampled;
    for (const Transform34& t : forest) {
        const glm::dvec3 d = glm::dvec3(t[3], eye.y, t[11]) - eye;
        if (glm::dot(d, forward) > 0.8 * glm::length(d)) sampled.push_back(t);
    }
    std::sort(sampled.begin(), sampled.end(), [&](const Transform34& a, const Transform34& b) {
        return glm::length(glm::dvec3(a[3], a[7], a[11]) - eye) < glm::length(glm::dvec3(b[3], b[7], b[11]) - eye);
    });
    sampled.resize(std::min<size_t>(o.crownTrees, sampled.size()));
    if (sampled.empty()) {
        std::fprintf(stderr, "error: no tree in front of the camera\n");
        return 1;
    }
    uint32_t leafSamples = 0;
    std::vector<Sample> samples = samplePoints(tree, sampled, alpha, &leafSamples);
    const glm::dvec3 toLight = -glm::normalize(glm::dvec3(o.light[0], o.light[1], o.light[2]));
    const scene::CanopyGeometry& g = tree.geometry;
    const reference::InstancedScene all(g.positions, g.indices, g.leafIds, forest);
    const size_t per = leafSamples / sampled.size();  // leaf samples per sampled tree, tree by tree
    for (size_t i = 0; i < samples.size(); ++i) {
        // Own: through the sample's own tree only (ground samples: through their tree's column too).
        const size_t t = i < leafSamples ? i / per : (i - leafSamples) / 81;
        const reference::InstancedScene own(g.positions, g.indices, g.leafIds, {sampled[t]});
        samples[i].exactOwn = reference::transmittance(own, g.leafTransparency, glm::dvec3(samples[i].point), toLight);
        samples[i].exactForest = reference::transmittance(all, g.leafTransparency, glm::dvec3(samples[i].point), toLight);
    }
    // alone: each sampled tree in its own fitted map; own: each alone in the forest's cascades.
    double aloneError = 0.0;
    std::vector<glm::vec4> ownResult(samples.size());
    for (size_t t = 0; t < sampled.size(); ++t) {
        const FoliageDraw draw = drawOf(mesh.get(), &sampled[t], 1);
        if (!renderFrame(host, alone.get(), frameOf(o, nullptr, &draw, kShaderConsumer))) return 1;
        const std::vector<glm::vec4> r = evaluate(host, alone.get(), samples);
        for (size_t i = t * per; i < (t + 1) * per; ++i) aloneError += std::abs(double(r[i].z) - samples[i].exactOwn);
        if (!renderFrame(host, cascades.get(), frameOf(o, &camera, &draw, kShaderConsumer))) return 1;
        const std::vector<glm::vec4> c = evaluate(host, cascades.get(), samples);
        for (size_t i = t * per; i < (t + 1) * per; ++i) ownResult[i] = c[i];
    }
    FoliageDraw draw = drawOf(mesh.get(), forest.data(), count);
    if (!renderFrame(host, cascades.get(), frameOf(o, &camera, &draw, kShaderConsumer))) return 1;
    const std::vector<glm::vec4> forestResult = evaluate(host, cascades.get(), samples);
    // Also in leaves in front (optical depth): T = alpha^n, so n = log T / log alpha (capped at 40
    // leaves where T underflows): the absolute T error shrinks as a dense forest darkens everything,
    // the count error does not.
    auto leavesInFront = [&](double t) { return std::min(40.0, std::log(std::max(t, 1e-300)) / std::log(double(alpha))); };
    double ownError = 0.0, forestError = 0.0, meanOwn = 0.0, meanForest = 0.0, receiverError = 0.0;
    double ownDepth = 0.0, forestDepth = 0.0, ownBias = 0.0, forestBias = 0.0;
    std::vector<double> ownAbs, forestAbs;
    for (size_t i = 0; i < samples.size(); ++i) {
        if (i < leafSamples) {
            ownAbs.push_back(std::abs(double(ownResult[i].z) - samples[i].exactOwn));
            forestAbs.push_back(std::abs(double(forestResult[i].z) - samples[i].exactForest));
            ownError += ownAbs.back();
            forestError += forestAbs.back();
            meanOwn += samples[i].exactOwn;
            meanForest += samples[i].exactForest;
            const double ownDelta = leavesInFront(ownResult[i].z) - leavesInFront(samples[i].exactOwn);
            const double forestDelta = leavesInFront(forestResult[i].z) - leavesInFront(samples[i].exactForest);
            ownDepth += std::abs(ownDelta), ownBias += ownDelta;
            forestDepth += std::abs(forestDelta), forestBias += forestDelta;
        } else {
            receiverError += std::abs(double(forestResult[i].w) - samples[i].exactForest);
        }
    }
    const double n = double(leafSamples), receivers = double(samples.size() - leafSamples);
    std::printf("crowns trees=%u points=%u map=%u alone_mae=%.4f own_mae=%.4f forest_mae=%.4f forest_vs_own=%.3f "
                "exact_mean_own=%.4f exact_mean_forest=%.4f receivers_mae=%.4f\n",
                count, leafSamples, o.map, aloneError / n, ownError / n, forestError / n,
                ownError > 0 ? forestError / ownError : 0.0, meanOwn / n, meanForest / n, receiverError / receivers);
    std::printf("crowns_depth trees=%u own_leaves_mae=%.3f own_leaves_bias=%.3f forest_leaves_mae=%.3f forest_leaves_bias=%.3f "
                "own_p95=%.4f forest_p95=%.4f\n",
                count, ownDepth / n, ownBias / n, forestDepth / n, forestBias / n, bench::percentile(ownAbs, 0.95),
                bench::percentile(forestAbs, 0.95));
    return 0;
}
