// canopy_bench_lod: foliage level of detail (issue 17, docs/lod.md) on the default forest view of
// the measurement tools (forest_view.h: the procedural tree planted on a grid, a camera standing in
// it). Each instance gets its shading level from its distance and projected leaf size (a viewport of
// --viewport-height pixels at the camera's fov) and a light level per cascade (never finer; coarser
// where a leaf is below --light-texels texels), grouped into draws by samples/renderer/lod_draws.h.
//
// Default mode: the light pass's GPU time with LOD off and on (interleaved repetitions, paired
// ratio), and the leaves each pass draws:
//   lod_time instances=<n> map=<n> cascades=<n> off_ms=<ms> on_ms=<ms> speedup=<r>
//   lod_leaves cascade=<c> off=<n> on=<n> ratio=<r>   (leaves in the light draws, before culling)
//   lod_shading_leaves off=<n> on=<n> ratio=<r>        (leaves the main pass draws)
//   lod_main_time size=WxH drawn=<instances in view> off_ms=<ms> on_ms=<ms> speedup=<r>
//   lod_frame_time off_ms=<ms> on_ms=<ms> speedup=<r>  lod_forest_speedup: <paired frame ratio>
// The frames (main pass, and the whole frame: the renderer's own light pass, depth pass and main pass)
// are the sample renderer's (render::SceneRenderer, RenderSettings::lod off / on) drawing the same forest
// (the tree with its trunk and branches, one instance set) from the same camera, timed in the same
// repetitions as the tool's light pass; --images draws its pictures with it too.
// --lod-passes light|shading: LOD on in that pass only (the other at full detail), to tell the errors apart.
// --errors: V (canopy_cascades.glsl's leaf transmittance, evaluated on the GPU) against the exact ray
// cast of the FULL-DETAIL forest (ctest/reference/light_transmittance.h), at points on the leaves as
// shading draws them (LOD on: the kept leaves, grown; off: every leaf), for trees binned by distance:
//   lod_error bin=<a>-<b> trees=<n> points_off=<n> points_on=<n> off_mae=.. on_mae=.. delta=.. leaves_on=<mean k>
//   lod_error_beyond trees_from=<m> off_mae=.. on_mae=.. delta=..
#include <canopy/canopy.h>
#include <canopy/lod.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "forest_view.h"
#include "gpu_helpers.h"
#include "light_transmittance.h"
#include "image_io.h"
#include "lod_draws.h"
#include "scene_renderer.h"

using namespace canopy;
using reference::Transform34;

namespace {

struct Options {
    uint32_t instances = 1000, leaves = 2000, map = 1024, cascades = 3, reps = 5, warmup = 1, binTrees = 3;
    bench::ImageSize size{1280, 720};  // the main pass's image (its height is the LOD's viewport)
    float spacing = 5.f, shadowDistance = 60.f;
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
    scene::LodSettings lod;
    bool errors = false;
    std::string imagesDir;  // --images DIR: single-tree images at 10, 30, 100 m, LOD off / on
    // Which passes use LOD when it is on (the others draw full detail): both, light, shading.
    std::string passes = "both";
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"light-pass and main-pass time and leaves drawn with LOD off and on at the default forest view; "
                 "V against the exact ray cast by distance (--errors)",
                 "canopy_bench_lod"};
    const uint32_t most = 0xFFFFFFFFu;
    bench::addUint(app, "--instances", &o->instances, 1, 100000, "trees of the forest");
    bench::addUint(app, "--leaves", &o->leaves, 1, most, "leaves per tree");
    bench::addUint(app, "--map", &o->map, 8, 4096, "light-map size");
    bench::addUint(app, "--cascades", &o->cascades, 1, kMaxCascades, "cascades");
    bench::addUint(app, "--reps", &o->reps, 1, most, "timed repetitions");
    bench::addUint(app, "--warmup", &o->warmup, 0, most, "untimed repetitions first");
    bench::addUint(app, "--bin-trees", &o->binTrees, 1, most, "trees sampled per distance bin (--errors)");
    bench::addFloat(app, "--spacing", &o->spacing, 0.1f, 1000.f, "tree spacing, m");
    bench::addFloat(app, "--shadow-distance", &o->shadowDistance, 1.f, 100000.f, "cascades' far distance, m");
    bench::addImageSize(app, "--size", &o->size, "the main pass's image");
    bench::addDirection(app, "--light", o->light, "light direction x,y,z");
    // The LOD thresholds are checked together by scene::lodSettingsError below, as the renderer does.
    bench::addFloat(app, "--lod-full-px", &o->lod.fullDetailPixels, -1e30f, 1e30f, "LodSettings::fullDetailPixels");
    bench::addFloat(app, "--lod-lowest-px", &o->lod.lowestDetailPixels, -1e30f, 1e30f, "LodSettings::lowestDetailPixels");
    bench::addFloat(app, "--lod-light-texels", &o->lod.lightTexels, -1e30f, 1e30f, "LodSettings::lightTexels");
    app.add_flag_callback("--lod-light-own", [o] { o->lod.lightFollowsShading = false; },
                          "the light pass picks its own levels (LodSettings::lightFollowsShading off)");
    app.add_option("--lod-passes", o->passes, "which passes use LOD when it is on")
        ->check(CLI::IsMember({"both", "light", "shading"}))
        ->capture_default_str();
    app.add_flag("--errors", o->errors, "V against the exact ray cast of the full-detail forest, by distance");
    app.add_option("--images", o->imagesDir, "single-tree images at 10, 30, 100 m, LOD off / on, into DIR")
        ->check([](const std::string& v) { return v.empty() ? std::string("an empty folder name") : std::string(); });
    if (!bench::parseCommandLine(app, argc, argv)) return false;
    const std::string lodError = scene::lodSettingsError(o->lod);
    if (!lodError.empty()) {
        std::fprintf(stderr, "canopy_bench_lod: error: %s\n", lodError.c_str());
        return false;
    }
    return true;
}

// The asset: the procedural tree with its triangles in leaf order, as a mesh with leaf centres.
struct Asset {
    bench::Foliage tree;
    scene::FoliageLod lod;
    test::FoliageMeshPtr mesh;
};

bool makeAsset(Context* context, uint32_t leaves, Asset* out) {
    out->tree = bench::makeTree(leaves);
    out->lod = scene::orderFoliageForLod(out->tree.geometry);
    FoliageMeshDesc desc;
    desc.arrays = out->tree.geometry.geometry();
    desc.masks = out->tree.geometry.masks();
    desc.leafGrowth = true;
    FoliageMesh* mesh = nullptr;
    if (createFoliageMesh(context, desc, &mesh) != Result::Success) {
        std::fprintf(stderr, "error: createFoliageMesh failed\n");
        return false;
    }
    out->mesh.reset(mesh);
    return true;
}

test::LightPassPtr makePass(Context* context, const Options& o) {
    InstancedLightPassDesc desc;
    desc.width = desc.height = o.map;
    desc.cascadeCount = o.cascades;
    desc.maxInstances = o.instances;
    LightPass* pass = nullptr;
    if (createInstancedLightPass(context, desc, &pass) != Result::Success) {
        std::fprintf(stderr, "error: createInstancedLightPass failed\n");
        return nullptr;
    }
    return test::LightPassPtr(pass);
}

// The map is read by the main pass (fragment) and the evaluator (compute).
const ImageState kShaderConsumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                                 VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                 VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};

// Records, submits and times one light-pass frame of `draws` (GPU ns; -1 on failure).
double recordFrame(host::VulkanHost& host, LightPass* pass, const Options& o, const CascadeCamera& camera,
                   const std::vector<FoliageDraw>& draws) {
    LightPassFrame frame;
    std::memcpy(frame.light.direction, o.light, sizeof o.light);
    frame.camera = &camera;
    frame.draws = draws.data();
    frame.drawCount = uint32_t(draws.size());
    frame.consumer = kShaderConsumer;
    return bench::submitAndTime(host, pass, [&](VkCommandBuffer cmd) { return recordLightPassFrame(pass, cmd, frame); });
}

render::LodView viewOf(const CascadeCamera& camera, const Options& o) {
    render::LodView view;
    view.eye = glm::vec3(camera.position[0], camera.position[1], camera.position[2]);
    view.tanHalfFovY = camera.tanHalfFovY;
    view.viewportHeight = float(o.size.height);
    return view;
}

// Both levels of detail for the frame: off (every instance at full detail) and on. The cascades'
// texel sizes depend only on the projection: one frame of `off` gives them.
bool buildDraws(host::VulkanHost& host, LightPass* pass, const Asset& asset, const Options& o, const CascadeCamera& camera,
                const std::vector<Transform34>& forest, render::LodDraws* off, render::LodDraws* on) {
    const render::LodView view = viewOf(camera, o);
    off->build(asset.lod, o.lod, asset.mesh.get(), forest.front().data(), uint32_t(forest.size()), view, nullptr, false);
    if (recordFrame(host, pass, o, camera, off->lightDraws()) < 0) return false;
    const LightCascadesInfo info = lightCascadesInfo(pass);
    on->build(asset.lod, o.lod, asset.mesh.get(), forest.front().data(), uint32_t(forest.size()), view, &info, true);
    return true;
}

// The camera's view-projection (Vulkan depth 0..1; the main pass flips y in its viewport).
glm::mat4 viewProjection(const CascadeCamera& camera, const Options& o) {
    const glm::vec3 eye(camera.position[0], camera.position[1], camera.position[2]);
    const glm::vec3 forward(camera.forward[0], camera.forward[1], camera.forward[2]);
    const glm::mat4 view = glm::lookAtRH(eye, eye + forward, glm::vec3(0.f, 1.f, 0.f));
    const glm::mat4 proj = glm::perspectiveRH_ZO(2.f * std::atan(camera.tanHalfFovY), float(o.size.width) / float(o.size.height), 0.1f, 2000.f);
    return proj * view;
}

// What the main pass draws of the forest: the instances whose crown sphere meets the view frustum
// and their leaves, at full detail (`lod` null) or at each instance's shading level.
struct ShadedForest {
    size_t instances = 0;
    uint64_t leaves = 0;
};
ShadedForest shadedForest(const Asset& asset, const std::vector<Transform34>& forest, const glm::mat4& viewProj,
                          const render::LodDraws* lod) {
    glm::vec4 planes[6];
    const glm::mat4 m = glm::transpose(viewProj);
    for (int i = 0; i < 3; ++i) planes[2 * i] = m[3] + m[i], planes[2 * i + 1] = m[3] - m[i];
    planes[4] = m[2];  // z >= 0 (depth 0..1)
    ShadedForest out;
    for (size_t i = 0; i < forest.size(); ++i) {
        const float* t = forest[i].data();
        const glm::vec3 c(glm::dvec3(reference::transformPoint(forest[i], glm::dvec3(asset.lod.crownCentre))));
        // The crown's sphere, grown by what the coarsest default level adds (the same for off and on).
        const float r = (asset.lod.crownRadius + 8.f * asset.lod.leafRadius) * scene::lodInstanceScale(t);
        bool inside = true;
        for (int p = 0; p < 5 && inside; ++p) inside = glm::dot(glm::vec3(planes[p]), c) + planes[p].w >= -r * glm::length(glm::vec3(planes[p]));
        if (!inside) continue;
        const scene::LodLevel level = scene::lodLevel(asset.lod, lod ? lod->instanceLeaves()[i] : asset.lod.leafCount);
        ++out.instances;
        out.leaves += level.indexCount / 6;  // two triangles a leaf
    }
    return out;
}

// The asset's tree (foliage, trunk and branches) planted at `forest` as one instance set: the scene the
// sample renderer draws instanced, with its own LOD stage (RenderSettings::lod).
scene::Scene forestScene(const Asset& asset, const std::vector<Transform34>& forest) {
    scene::Scene s = asset.tree.scene;  // the procedural tree stands at the origin: object space = its world space
    s.instanceSets = {{"tree", {}}};
    for (scene::Primitive& p : s.primitives) p.instanceSet = 0;
    for (const Transform34& t : forest) {
        glm::mat4 m(1.f);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) m[c][r] = t[size_t(4 * r + c)];
        s.instanceSets[0].transforms.push_back(m);
    }
    return s;
}

// The sample renderer's frame of `scene` from `camera`, LOD off or on in both passes (o.lod's thresholds),
// with the light pass's map, cascades and reach of the tool's own pass.
std::unique_ptr<render::SceneRenderer> makeRenderer(host::VulkanHost& host, const scene::Scene& scene, const Options& o,
                                                    const CascadeCamera& camera, bool lodOn, render::FrameParams* frame) {
    render::RenderSettings s;
    s.width = o.size.width, s.height = o.size.height;
    const glm::vec3 eye(camera.position[0], camera.position[1], camera.position[2]);
    s.cameraPosition = eye;
    s.cameraTarget = eye + glm::vec3(camera.forward[0], camera.forward[1], camera.forward[2]);
    s.fovYDegrees = glm::degrees(2.f * std::atan(camera.tanHalfFovY));
    s.lightDirection = glm::vec3(o.light[0], o.light[1], o.light[2]);
    s.lightMapSize = o.map;
    s.cascades = o.cascades;
    s.shadowDistance = camera.shadowDistance;
    s.lod = lodOn;
    s.lodSettings = o.lod;
    std::string error;
    std::unique_ptr<render::SceneRenderer> r = render::SceneRenderer::create(host, scene, s, &error);
    if (r && r->frameFromSettings(frame, &error)) return r;
    std::fprintf(stderr, "error: the sample renderer (LOD %s): %s\n", lodOn ? "on" : "off", error.c_str());
    return nullptr;
}

int runTiming(host::VulkanHost& host, Context* context, const Options& o) {
    Asset asset;
    if (!makeAsset(context, o.leaves, &asset)) return 1;
    test::LightPassPtr pass = makePass(context, o);
    if (!pass) return 1;
    const std::vector<Transform34> forest = bench::plantForest(o.instances, o.spacing, 7);
    const CascadeCamera camera = bench::forestCamera(o.shadowDistance);
    render::LodDraws off, on;
    if (!buildDraws(host, pass.get(), asset, o, camera, forest, &off, &on)) return 1;
    const scene::Scene scene = forestScene(asset, forest);
    render::FrameParams frames[2];
    const std::unique_ptr<render::SceneRenderer> renderers[2] = {makeRenderer(host, scene, o, camera, false, &frames[0]),
                                                                 makeRenderer(host, scene, o, camera, true, &frames[1])};
    if (!renderers[0] || !renderers[1]) return 1;
    const glm::mat4 viewProj = viewProjection(camera, o);
    const ShadedForest shadedOff = shadedForest(asset, forest, viewProj, nullptr), shadedOn = shadedForest(asset, forest, viewProj, &on);
    std::vector<double> lightNs[2], mainMs[2], frameMs[2];
    std::string error;
    for (uint32_t rep = 0; rep < o.warmup + o.reps; ++rep) {
        for (int k = 0; k < 2; ++k) {  // a b b a ...: drift hits both alike
            const int lodOn = (k + int(rep)) % 2;
            const double l = recordFrame(host, pass.get(), o, camera, lodOn ? on.lightDraws() : off.lightDraws());
            render::FrameParams frame = frames[lodOn];
            frame.readBack = false, frame.timed = true;
            render::FrameTiming timing;
            if (l < 0 || !renderers[lodOn]->renderFrame(frame, nullptr, &timing, &error)) {
                std::fprintf(stderr, "error: a pass failed %s\n", error.c_str());
                return 1;
            }
            if (rep < o.warmup) continue;
            lightNs[lodOn].push_back(l), mainMs[lodOn].push_back(timing.mainPassNs * 1e-6), frameMs[lodOn].push_back(timing.totalNs() * 1e-6);
        }
    }
    std::printf("lod_time instances=%u map=%u cascades=%u off_ms=%.3f on_ms=%.3f speedup=%.3f\n", o.instances, o.map, o.cascades,
                bench::median(lightNs[0]) * 1e-6, bench::median(lightNs[1]) * 1e-6, bench::medianOfPairedRatios(lightNs[0], lightNs[1]));
    std::printf("lod_main_time size=%ux%u drawn=%zu off_ms=%.3f on_ms=%.3f speedup=%.3f\n", o.size.width, o.size.height, shadedOff.instances,
                bench::median(mainMs[0]), bench::median(mainMs[1]), bench::medianOfPairedRatios(mainMs[0], mainMs[1]));
    std::printf("lod_frame_time off_ms=%.3f on_ms=%.3f speedup=%.3f\n", bench::median(frameMs[0]), bench::median(frameMs[1]),
                bench::medianOfPairedRatios(frameMs[0], frameMs[1]));
    for (uint32_t c = 0; c < o.cascades; ++c)
        std::printf("lod_leaves cascade=%u off=%llu on=%llu ratio=%.3f\n", c, static_cast<unsigned long long>(off.lightLeaves(0)),
                    static_cast<unsigned long long>(on.lightLeaves(c)), double(off.lightLeaves(0)) / double(std::max<uint64_t>(1, on.lightLeaves(c))));
    const uint64_t drawnOff = shadedOff.leaves, drawnOn = shadedOn.leaves;
    std::printf("lod_shading_leaves off=%llu on=%llu ratio=%.3f\n", static_cast<unsigned long long>(drawnOff),
                static_cast<unsigned long long>(drawnOn), double(drawnOff) / double(std::max<uint64_t>(1, drawnOn)));
    std::printf("lod_forest_speedup: %s\n", bench::pairedText(bench::pairedRatios(frameMs[0], frameMs[1])).c_str());
    return 0;
}

}  // namespace

int runErrors(host::VulkanHost& host, Context* context, const Options& o);
int runImages(host::VulkanHost& host, Context* context, const Options& o);

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    int rc = 0;
    {
        bench::ContextPtr context = bench::makeContext(*host);
        if (!context) return 1;
        rc = !o.imagesDir.empty() ? runImages(*host, context.get(), o)
                                  : (o.errors ? runErrors(*host, context.get(), o) : runTiming(*host, context.get(), o));
    }
    if (bench::validationErrors() > 0) {
        std::fprintf(stderr, "error: %d validation errors\n", bench::validationErrors());
        return 1;
    }
    return rc;
}

// ---- --errors ----
namespace {

// Sample points on the leaves of instance `t` as shading draws them at `level`: for every
// `stride`-th kept leaf, its centre and its corners pulled half way to it, the leaf grown by the level.
void leafPoints(const Asset& asset, const Transform34& t, const scene::LodLevel& level, uint32_t stride, std::vector<glm::vec4>* out) {
    const scene::CanopyGeometry& g = asset.tree.geometry;
    const float alpha = g.leafTransparency.empty() ? 0.f : g.leafTransparency.front();
    for (uint32_t r = 0; r < level.leaves; r += stride) {
        const uint32_t begin = asset.lod.prefixIndices[r], end = asset.lod.prefixIndices[r + 1];
        std::vector<uint32_t> vertices(g.indices.begin() + begin, g.indices.begin() + end);
        std::sort(vertices.begin(), vertices.end());
        vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
        glm::dvec3 centre(0.0);
        for (uint32_t v : vertices) centre += glm::dvec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]) / double(vertices.size());
        out->push_back(glm::vec4(glm::vec3(reference::transformPoint(t, centre)), alpha));
        for (uint32_t v : vertices) {
            const glm::dvec3 p(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]);
            out->push_back(glm::vec4(glm::vec3(reference::transformPoint(t, centre + 0.5 * double(level.leafGrowth) * (p - centre))), alpha));
        }
    }
}

// The full-detail leaves of the instances within `radius` (horizontally) of `centre`, world space.
reference::LightCasters castersNear(const Asset& asset, const std::vector<Transform34>& forest, glm::dvec3 centre, double radius) {
    const scene::CanopyGeometry& g = asset.tree.geometry;
    std::vector<reference::Triangle> triangles;
    for (const Transform34& t : forest) {
        if (glm::length(glm::dvec2(t[3] - centre.x, t[11] - centre.z)) > radius) continue;
        for (size_t i = 0; i + 2 < g.indices.size(); i += 3) {
            reference::Triangle tri;
            glm::dvec3* corner[3] = {&tri.a, &tri.b, &tri.c};
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = g.indices[i + size_t(k)];
                *corner[k] = reference::transformPoint(t, glm::dvec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]));
            }
            tri.leafId = g.leafIds[g.indices[i]];
            tri.index = uint32_t(triangles.size());
            triangles.push_back(tri);
        }
    }
    std::vector<double> transparency(g.leafTransparency.begin(), g.leafTransparency.end());
    if (transparency.empty()) transparency.assign(g.leafCount, 0.0);
    return reference::LightCasters(std::move(triangles), std::move(transparency));
}

struct Bin {
    float lo, hi;
    std::vector<uint32_t> trees;
    double offError = 0, onError = 0;
    size_t offPoints = 0, onPoints = 0;
    double onLeaves = 0;
};

// Up to `count` instances in view whose LOD distance falls in each bin, spread over the bin.
void pickTrees(const Asset& asset, const std::vector<Transform34>& forest, const CascadeCamera& camera, uint32_t count,
               std::vector<Bin>* bins) {
    const glm::dvec3 eye(camera.position[0], camera.position[1], camera.position[2]);
    const glm::dvec3 forward(camera.forward[0], camera.forward[1], camera.forward[2]);
    for (Bin& bin : *bins) {
        std::vector<std::pair<float, uint32_t>> inBin;
        for (uint32_t i = 0; i < forest.size(); ++i) {
            const glm::dvec3 d = glm::dvec3(forest[i][3], eye.y, forest[i][11]) - eye;
            const float distance = scene::lodDistance(asset.lod, forest[i].data(), glm::vec3(eye));
            if (glm::dot(d, forward) > 0.8 * glm::length(d) && distance >= bin.lo && distance < bin.hi) inBin.push_back({distance, i});
        }
        std::sort(inBin.begin(), inBin.end());
        for (uint32_t k = 0; k < count && k < inBin.size(); ++k) bin.trees.push_back(inBin[k * inBin.size() / count].second);
    }
}

double meanAbsoluteError(const std::vector<glm::vec4>& values, const std::vector<double>& exact) {
    double sum = 0;
    for (size_t i = 0; i < exact.size(); ++i) sum += std::abs(double(values[i].z) - exact[i]);
    return exact.empty() ? 0.0 : sum / double(exact.size());
}

}  // namespace

int runErrors(host::VulkanHost& host, Context* context, const Options& o) {
    Asset asset;
    if (!makeAsset(context, o.leaves, &asset)) return 1;
    test::LightPassPtr offPass = makePass(context, o), onPass = makePass(context, o);
    if (!offPass || !onPass) return 1;
    const std::vector<Transform34> forest = bench::plantForest(o.instances, o.spacing, 7);
    const CascadeCamera camera = bench::forestCamera(o.shadowDistance);
    render::LodDraws off, on;
    const bool lightLod = o.passes != "shading", shadingLod = o.passes != "light";
    if (!buildDraws(host, offPass.get(), asset, o, camera, forest, &off, &on) ||
        recordFrame(host, onPass.get(), o, camera, lightLod ? on.lightDraws() : off.lightDraws()) < 0)
        return 1;
    std::vector<Bin> bins = {{0.f, 10.f, {}}, {10.f, 30.f, {}}, {30.f, 60.f, {}}, {60.f, 100.f, {}}};
    pickTrees(asset, forest, camera, o.binTrees, &bins);
    const glm::dvec3 light = glm::normalize(glm::dvec3(o.light[0], o.light[1], o.light[2]));
    const uint32_t stride = std::max(1u, asset.lod.leafCount / 150);
    const LightCascadesInfo offInfo = lightCascadesInfo(offPass.get()), onInfo = lightCascadesInfo(onPass.get());
    for (Bin& bin : bins) {
        for (uint32_t tree : bin.trees) {
            const Transform34& t = forest[tree];
            const reference::LightCasters casters = castersNear(asset, forest, glm::dvec3(t[3], 0.0, t[11]), 15.0);
            const uint32_t k = shadingLod ? on.instanceLeaves()[tree] : asset.lod.leafCount;
            for (int lodOn = 0; lodOn < 2; ++lodOn) {
                std::vector<glm::vec4> points;
                leafPoints(asset, t, scene::lodLevel(asset.lod, lodOn ? k : asset.lod.leafCount), lodOn ? std::max(1u, k / 150) : stride, &points);
                std::vector<double> exact;
                for (const glm::vec4& p : points) exact.push_back(casters.transmittance(glm::dvec3(p), light, 1e-4));
                const std::vector<glm::vec4> v = test::evaluateCascades(host, lodOn ? onInfo : offInfo, points);
                if (v.size() != points.size()) return 1;
                (lodOn ? bin.onError : bin.offError) += meanAbsoluteError(v, exact) * double(points.size());
                (lodOn ? bin.onPoints : bin.offPoints) += points.size();
            }
            bin.onLeaves += double(k) / double(bin.trees.size());
        }
    }
    double offBeyond = 0, onBeyond = 0, nOff = 0, nOn = 0;
    for (const Bin& bin : bins) {
        if (bin.trees.empty()) continue;
        const double offMae = bin.offError / double(bin.offPoints), onMae = bin.onError / double(bin.onPoints);
        std::printf("lod_error bin=%.0f-%.0f trees=%zu points_off=%zu points_on=%zu off_mae=%.4f on_mae=%.4f delta=%.4f leaves_on=%.0f\n",
                    double(bin.lo), double(bin.hi), bin.trees.size(), bin.offPoints, bin.onPoints, offMae, onMae, onMae - offMae, bin.onLeaves);
        if (bin.lo >= 30.f && bin.hi <= o.shadowDistance) offBeyond += bin.offError, onBeyond += bin.onError, nOff += double(bin.offPoints), nOn += double(bin.onPoints);
    }
    if (nOff > 0)
        std::printf("lod_error_beyond from=30 to=%.0f off_mae=%.4f on_mae=%.4f delta=%.4f\n", double(o.shadowDistance), offBeyond / nOff,
                    onBeyond / nOn, onBeyond / nOn - offBeyond / nOff);
    return 0;
}

// ---- --images ----
namespace {

struct ImageDiff {
    uint32_t coveredOff = 0, coveredOn = 0, union_ = 0, differing = 0;
    double meanAbs = 0;              // over the pixels either image covers, 0..255, RGB averaged
    double block4 = 0, block16 = 0;  // the same over 4x4 / 16x16-pixel block means (how it looks from further away)
    glm::dvec3 meanOff{0.0}, meanOn{0.0};
    uint32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the box of the covered pixels
};

// Mean |a - b| of `block` x `block` block means (RGB, 0..255), over the blocks either image covers.
double blockDifference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, VkExtent2D e, uint32_t block) {
    double sum = 0;
    uint32_t blocks = 0;
    for (uint32_t by = 0; by < e.height; by += block)
        for (uint32_t bx = 0; bx < e.width; bx += block) {
            glm::dvec3 ma(0.0), mb(0.0);
            bool covered = false;
            uint32_t n = 0;
            for (uint32_t y = by; y < std::min(e.height, by + block); ++y)
                for (uint32_t x = bx; x < std::min(e.width, bx + block); ++x, ++n) {
                    const size_t i = 4 * (size_t(y) * e.width + x);
                    covered = covered || a[i + 3] > 0 || b[i + 3] > 0;
                    ma += glm::dvec3(a[i], a[i + 1], a[i + 2]), mb += glm::dvec3(b[i], b[i + 1], b[i + 2]);
                }
            if (!covered) continue;
            const glm::dvec3 d = glm::abs(ma - mb) / double(n);
            sum += (d.x + d.y + d.z) / 3.0;
            ++blocks;
        }
    return blocks ? sum / blocks : 0.0;
}

// Covered = the tree's pixels (alpha 1; the sky clears to alpha 0). Differing: a channel off by more than 8/255.
// The diff image: 255 - 4 |a - b| per channel.
ImageDiff compareImages(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, VkExtent2D e, std::vector<uint8_t>* diffImage) {
    ImageDiff d;
    d.x0 = e.width, d.y0 = e.height;
    diffImage->assign(a.size(), 255);
    for (size_t i = 0; i < a.size(); i += 4) {
        const bool inA = a[i + 3] > 0, inB = b[i + 3] > 0;
        if (inA || inB) {
            const uint32_t x = uint32_t((i / 4) % e.width), y = uint32_t((i / 4) / e.width);
            d.x0 = std::min(d.x0, x), d.y0 = std::min(d.y0, y), d.x1 = std::max(d.x1, x + 1), d.y1 = std::max(d.y1, y + 1);
        }
        d.coveredOff += inA, d.coveredOn += inB;
        int worst = 0;
        for (int k = 0; k < 3; ++k) {
            const int delta = std::abs(int(a[i + k]) - int(b[i + k]));
            worst = std::max(worst, delta);
            (*diffImage)[i + k] = uint8_t(255 - std::min(255, 4 * delta));
        }
        if (!inA && !inB) continue;
        ++d.union_;
        d.meanAbs += (std::abs(int(a[i]) - int(b[i])) + std::abs(int(a[i + 1]) - int(b[i + 1])) + std::abs(int(a[i + 2]) - int(b[i + 2]))) / 3.0;
        d.differing += worst > 8 ? 1u : 0u;
        if (inA) d.meanOff += glm::dvec3(a[i], a[i + 1], a[i + 2]);
        if (inB) d.meanOn += glm::dvec3(b[i], b[i + 1], b[i + 2]);
    }
    if (d.union_ > 0) d.meanAbs /= d.union_;
    d.block4 = blockDifference(a, b, e, 4), d.block16 = blockDifference(a, b, e, 16);
    if (d.coveredOff > 0) d.meanOff /= double(d.coveredOff);
    if (d.coveredOn > 0) d.meanOn /= double(d.coveredOn);
    return d;
}

// The part of the image around the tree (its box and a margin of 8 pixels), opaque.
bool savePng(const std::string& path, VkExtent2D extent, const std::vector<uint8_t>& rgba, const ImageDiff& box) {
    const uint32_t x0 = box.x0 > 8 ? box.x0 - 8 : 0, y0 = box.y0 > 8 ? box.y0 - 8 : 0;
    const uint32_t x1 = std::min(extent.width, std::max(box.x1, x0 + 1) + 8), y1 = std::min(extent.height, std::max(box.y1, y0 + 1) + 8);
    std::vector<uint8_t> crop;
    for (uint32_t y = y0; y < y1; ++y)
        for (uint32_t x = x0; x < x1; ++x) {
            const size_t i = 4 * (size_t(y) * extent.width + x);
            crop.insert(crop.end(), {rgba[i], rgba[i + 1], rgba[i + 2], 255});
        }
    std::string error;
    if (image::writePng(path, x1 - x0, y1 - y0, crop.data(), &error)) return true;
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return false;
}

}  // namespace

// One tree seen from 10, 30 and 100 m (eye at the crown's centre height), LOD off and on in both
// passes; images DIR/lod_<d>m_{off,on,diff}.png and one line per distance:
//   lod_image distance=<m> leaves=<k> growth=<g> leaf_px=<p> covered_off=<n> covered_on=<n>
//             mean_abs_diff=<0..255> block4_diff=.. block16_diff=.. differing=<fraction> mean_off=<r,g,b> mean_on=<r,g,b>
// (images cropped to the tree).
int runImages(host::VulkanHost& host, Context* context, const Options& o) {
    Asset asset;
    if (!makeAsset(context, o.leaves, &asset)) return 1;
    Options single = o;
    single.instances = 1;
    test::LightPassPtr pass = makePass(context, single);  // the levels printed: the renderer's LodDraws of the same view
    if (!pass) return 1;
    const std::vector<Transform34> one = {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))};
    const scene::Scene tree = forestScene(asset, one);
    const VkExtent2D extent{o.size.width, o.size.height};
    // One renderer per setting for the three views (the frame sets the camera): the cascades reach past the
    // farthest tree, as each view's own reach did for that view.
    const float distances[] = {10.f, 30.f, 100.f};
    const CascadeCamera reach = bench::forestCamera(distances[2] + 3.f * asset.lod.crownRadius + 5.f);
    render::FrameParams frames[2];
    const std::unique_ptr<render::SceneRenderer> renderers[2] = {makeRenderer(host, tree, single, reach, false, &frames[0]),
                                                                 makeRenderer(host, tree, single, reach, true, &frames[1])};
    if (!renderers[0] || !renderers[1]) return 1;
    for (float distance : distances) {
        CascadeCamera camera = bench::forestCamera(distance + 3.f * asset.lod.crownRadius + 5.f);
        const glm::vec3 eye = asset.lod.crownCentre - glm::vec3(0.f, 0.f, distance + asset.lod.crownRadius);
        for (int k = 0; k < 3; ++k) camera.position[k] = eye[k], camera.forward[k] = k == 2 ? 1.f : 0.f;
        camera.aspect = float(o.size.width) / float(o.size.height);
        render::LodDraws off, on;
        if (!buildDraws(host, pass.get(), asset, single, camera, one, &off, &on)) return 1;
        std::vector<uint8_t> images[2];
        for (int lodOn = 0; lodOn < 2; ++lodOn) {
            render::FrameParams frame = frames[lodOn];
            frame.camera.position = eye;
            frame.camera.target = eye + glm::vec3(0.f, 0.f, 1.f);
            render::RenderedImage image;
            std::string error;
            if (!renderers[lodOn]->renderFrame(frame, &image, nullptr, &error))
                return std::fprintf(stderr, "error: the LOD %s frame: %s\n", lodOn ? "on" : "off", error.c_str()), 1;
            images[lodOn] = image.rgba8;  // sRGB; alpha 255 where the frame has geometry, 0 on the sky
            for (size_t i = 3; i < images[lodOn].size(); i += 4) images[lodOn][i] = image.rgba[i] > 0.5f ? 255 : 0;
        }
        std::vector<uint8_t> diffImage;
        const ImageDiff d = compareImages(images[0], images[1], extent, &diffImage);
        const std::string stem = o.imagesDir + "/lod_" + std::to_string(int(distance)) + "m_";
        if (!savePng(stem + "off.png", extent, images[0], d) || !savePng(stem + "on.png", extent, images[1], d) ||
            !savePng(stem + "diff.png", extent, diffImage, d))
            return 1;
        const scene::LodLevel level = scene::lodLevel(asset.lod, on.instanceLeaves()[0]);
        const float pixels = scene::lodLeafPixels(asset.lod, 1.f, scene::lodDistance(asset.lod, one[0].data(), eye), camera.tanHalfFovY, float(o.size.height));
        std::printf("lod_image distance=%.0f leaves=%u growth=%.3f leaf_px=%.2f covered_off=%u covered_on=%u mean_abs_diff=%.3f "
                    "block4_diff=%.3f block16_diff=%.3f differing=%.4f mean_off=%.1f,%.1f,%.1f mean_on=%.1f,%.1f,%.1f\n",
                    double(distance), level.leaves, double(level.leafGrowth), double(pixels), d.coveredOff, d.coveredOn, d.meanAbs,
                    d.block4, d.block16, d.union_ ? double(d.differing) / d.union_ : 0.0, d.meanOff.x, d.meanOff.y, d.meanOff.z,
                    d.meanOn.x, d.meanOn.y, d.meanOn.z);
    }
    return 0;
}
