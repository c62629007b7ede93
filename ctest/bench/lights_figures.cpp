// canopy_lights_figures: the lights' figures of `canopy report` (issue 15 item 4): directional, spot
// and point lights on the procedural default tree and on the embedded forest (`canopy render --forest K`).
//
//   1. V against the exact ray cast, per light type: one frame of the sample renderer per scene with
//      four lights (the sun; a spot from below-side, 30 degrees, aimed at the crown; a point light
//      inside the crown, in its outer part; a point light outside it, above-side), each light's V
//      from the AOVs (V0..V3) against ctest/aov_reference.h from every pixel's P towards that light
//      (a spot's pixels outside its cone left out). "The crown": the tree's foliage bounds; in the
//      forest the tree nearest the middle. The tree from the default camera, the forest's middle tree
//      from 37 degrees above; their placement printed:
//        lights_view scene=.. crown_centre=x,y,z crown_radius=.. camera=x,y,z target=x,y,z
//        lights_light scene=.. type=.. position=x,y,z direction=x,y,z half_angle=..
//        lights_v_error scene=tree|forest light=directional|spot_below|point_inside|point_outside
//                       foliage_pixels=.. foliage_mae=.. foliage_mean_exact=.. receiver_pixels=.. receiver_mae=..
//                       shadowed_receiver_pixels=.. shadowed_receiver_mae=.. non_finite=..
//   2. The cost of each light type's Canopy pass (createInstancedLightPass of that type, one
//      identity instance of the default tree, --map per layer) against a depth-only shadow map of
//      the same type over the same foliage stream and map size (host_raster.h, the depth pass of
//      canopy_bench_light: D32, LESS + write, alpha-tested when the foliage has masks, --masks):
//      directional: one orthographic pass with Canopy's fitted matrix; spot: one perspective pass
//      with Canopy's layer matrix (the same window and near/far); point: a cube shadow map, the six
//      90-degree faces with Canopy's face matrices, in one submission. GPU timestamps around each,
//      interleaved (order alternating), the median of the per-repetition ratios:
//        light_cost type=directional|spot|point leaves=.. map=.. layers=1|6 masks=none|synthetic
//                   light_pass_ms=.. depth_pass_ms=.. light_pass_vs_depth_pass=..
//        spot_pass_vs_spot_shadow_map: R
//        point_pass_vs_cube_shadow_map: R
//   3. The frame (every light's Canopy pass + the main pass, the sample renderer, default tree)
//      against the number of lights, 1, 2, 4, 8, MIXED: light 0 the sun, then spot and point lights
//      alternating (a spot below-side at a new azimuth each, the points inside the crown and around
//      it); all renderers timed in every repetition (order alternating), ratios paired:
//        lights_frame lights=N kinds=d+s+p.. size=WxH map=.. light_pass_ms=.. main_pass_ms=.. frame_ms=.. frame_vs_one_light=..
// Options: --leaves N (4000) --trees K (9) --size WxH (320x240, part 1) --map M (1024, parts 1 and 2)
//          --reps R (7, part 2) --warmup W (2) --masks; part 3: --frame-size WxH (640x360) --frame-map M (512)
//          --frame-reps R (5) --frames F (1 per repetition) --counts 1,2,4,8 (1 first); --only v|cost|frame;
//          --quick. A measurement tool: the smoke test checks the form of its lines and that the V
//          errors are small (a broken pass shows there), never a timing.
#include <canopy/scene.h>

#include <glm/gtc/type_ptr.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_common.h"
#include "host_raster.h"
#include "renderer_figures.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t leaves = 4000, trees = 9, map = 1024;
    bench::ImageSize size{320, 240}, frameSize{640, 360};
    uint32_t frameMap = 512, reps = 7, warmup = 2, frameReps = 5, frames = 1;
    std::vector<uint32_t> counts{1, 2, 4, 8};  // part 3: the numbers of lights
    bool masks = false;
    std::string only;  // "v", "cost" or "frame": that part alone
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"the report's lights figures: V per light type against the exact ray cast, each type's pass against its "
                 "depth map, the frame against 1, 2, 4, 8 lights",
                 "canopy_lights_figures"};
    // First: CLI11 stores the options in the order they are added, so any option given beside --quick wins.
    app.add_flag_callback("--quick", [o] {
        o->leaves = 500, o->trees = 4, o->size = {160, 120}, o->map = 256;
        o->frameSize = {160, 90}, o->frameMap = 128, o->reps = 2, o->warmup = 1, o->frameReps = 2, o->frames = 1;
    }, "small scenes and few repetitions (the smoke test)");
    bench::addUint(app, "--leaves", &o->leaves, 1, 0xFFFFFFFFu, "leaves per tree");
    bench::addUint(app, "--trees", &o->trees, 1, 400, "trees of the embedded forest");
    app.add_flag("--masks", o->masks, "alpha masks on the leaves");
    bench::addImageSize(app, "--size", &o->size, "the V part's image", 4096);
    bench::addUint(app, "--map", &o->map, 16, 4096, "light-map size of the V and cost parts");
    app.add_option("--only", o->only, "that part alone")->check(CLI::IsMember({"v", "cost", "frame"}));
    bench::addImageSize(app, "--frame-size", &o->frameSize, "the frame part's image", 4096);
    bench::addUint(app, "--frame-map", &o->frameMap, 16, 4096, "light-map size of the frame part");
    bench::addList(app, "--counts", &o->counts, 1, render::kMaxSceneLights, "the numbers of lights of the frame part, from 1")
        ->check([](const std::string& text) {  // the ratios are to one light
            return text == "1" || text.rfind("1,", 0) == 0 ? std::string() : std::string("'" + text + "' must start at 1");
        });
    bench::addUint(app, "--reps", &o->reps, 1, 1000, "timed repetitions of the cost part");
    bench::addUint(app, "--warmup", &o->warmup, 0, 100, "untimed repetitions first");
    bench::addUint(app, "--frames", &o->frames, 1, 1000, "timed frames per repetition of the frame part");
    bench::addUint(app, "--frame-reps", &o->frameReps, 1, 1000, "repetitions of the frame part");
    return bench::parseCommandLine(app, argc, argv);
}

// ---- the scenes and their lights ----

struct Crown {
    glm::vec3 centre{0.f}, half{1.f};
    float radius() const { return glm::length(half); }  // of the box's bounding sphere
};

glm::vec3 boxCentre(const glm::vec3& lo, const glm::vec3& hi) { return 0.5f * (lo + hi); }

// The foliage bounds of the scene's tree nearest the middle of all its foliage (the flattened
// scene's foliage primitives: one per tree instance).
Crown middleCrown(const scene::Scene& s) {
    glm::vec3 lo, hi;
    s.bounds(scene::SurfaceClass::Foliage, &lo, &hi);
    const glm::vec3 middle = boxCentre(lo, hi);
    const scene::Scene flat = scene::expandInstances(s);
    Crown best{middle, 0.5f * (hi - lo)};
    float nearest = INFINITY;
    for (const scene::Primitive& p : flat.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage || p.positions.empty()) continue;
        glm::vec3 plo(INFINITY), phi(-INFINITY);
        for (const glm::vec3& q : p.positions) plo = glm::min(plo, q), phi = glm::max(phi, q);
        const glm::vec2 offset(boxCentre(plo, phi).x - middle.x, boxCentre(plo, phi).z - middle.z);
        if (glm::length(offset) < nearest) nearest = glm::length(offset), best = {boxCentre(plo, phi), 0.5f * (phi - plo)};
    }
    return best;
}

render::SceneLight directional() {
    render::SceneLight l;
    l.kind = canopy::LightType::Directional;
    l.direction = render::RenderSettings{}.lightDirection;
    return l;
}

// A spot below-side of the crown at `azimuthDegrees` (0: the docs' -x, +z side), aimed at its
// centre, 30 degrees half angle, 1.6 crown radii away.
render::SceneLight spotBelow(const Crown& c, float azimuthDegrees) {
    const float a = glm::radians(azimuthDegrees);
    const glm::vec3 side(-0.6f * std::cos(a) - 0.4f * std::sin(a), -0.5f, 0.4f * std::cos(a) - 0.6f * std::sin(a));
    render::SceneLight l;
    l.kind = canopy::LightType::Spot;
    l.position = c.centre + 1.6f * c.radius() * glm::normalize(side);
    l.direction = c.centre - l.position;
    l.halfAngleDegrees = 30.f;
    return l;
}

// A point light inside the crown, in its outer part (a lantern hung in the tree): halfway from the
// centre to the bounds on the side the cameras look from (a light at the centre of a dense crown
// leaves every leaf seen from outside nearly black: V = 0 would score well there).
render::SceneLight pointInside(const Crown& c) {
    render::SceneLight l;
    l.kind = canopy::LightType::Point;
    l.position = c.centre + c.half * glm::vec3(0.35f, 0.2f, 0.45f);
    return l;
}

// A point light outside the crown, above-side at `azimuthDegrees`, 1.4 crown radii from its centre.
render::SceneLight pointOutside(const Crown& c, float azimuthDegrees) {
    const float a = glm::radians(azimuthDegrees);
    render::SceneLight l;
    l.kind = canopy::LightType::Point;
    l.position = c.centre + 1.4f * c.radius() * glm::normalize(glm::vec3(0.6f * std::cos(a), 0.55f, 0.6f * std::sin(a)));
    return l;
}

scene::Scene defaultTree(uint32_t leaves) {
    scene::ProceduralTreeParams params;
    params.leafCount = leaves;
    return scene::makeProceduralTree(params);
}

scene::Scene embeddedForest(uint32_t trees, uint32_t leaves) {  // as `canopy render --forest K`
    scene::ProceduralForestParams params;
    params.treeCount = trees;
    params.tree.leafCount = leaves;
    return scene::makeProceduralForest(params);
}

// ---- 1. V against the exact ray cast ----

void printVError(const char* sceneName, const char* lightName, const test::AovError& e, size_t nonFinite) {
    std::printf("lights_v_error scene=%s light=%s foliage_pixels=%zu foliage_mae=%.4f foliage_mean_exact=%.4f receiver_pixels=%zu "
                "receiver_mae=%.4f shadowed_receiver_pixels=%zu shadowed_receiver_mae=%.4f non_finite=%zu\n",
                sceneName, lightName, e.foliage.pixels, e.foliage.meanAbsolute, e.foliage.meanExact, e.receiver.pixels,
                e.receiver.meanAbsolute, e.receiverShadowed.pixels, e.receiverShadowed.meanAbsolute, nonFinite);
}

// One frame of `s` from `eye` towards `at` with the four lights, each light's V against the ray cast.
bool vErrorsOf(host::VulkanHost& host, const Options& o, const scene::Scene& s, const char* sceneName, const Crown& crown,
               const glm::vec3& eye, const glm::vec3& at, std::string* error) {
    static const char* const kNames[4] = {"directional", "spot_below", "point_inside", "point_outside"};
    render::RenderSettings settings = bench::vAgainstRayCastSettings(o.size.width, o.size.height, o.map);
    settings.aovs = true;
    settings.lights = {directional(), spotBelow(crown, 0.f), pointInside(crown), pointOutside(crown, 40.f)};
    settings.cameraPosition = eye;
    settings.cameraTarget = at;
    render::RenderedImage image;
    if (!render::renderScene(host, s, settings, &image, nullptr, error)) return false;
    std::printf("lights_view scene=%s crown_centre=%.2f,%.2f,%.2f crown_radius=%.2f camera=%.2f,%.2f,%.2f target=%.2f,%.2f,%.2f\n",
                sceneName, crown.centre.x, crown.centre.y, crown.centre.z, crown.radius(), eye.x, eye.y, eye.z, at.x, at.y, at.z);
    for (const render::SceneLight& l : settings.lights)
        std::printf("lights_light scene=%s type=%s position=%.2f,%.2f,%.2f direction=%.2f,%.2f,%.2f half_angle=%.0f\n", sceneName,
                    render::lightTypeName(l.kind), l.position.x, l.position.y, l.position.z, l.direction.x, l.direction.y, l.direction.z,
                    double(l.halfAngleDegrees));
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(s);
    for (uint32_t k = 0; k < 4; ++k) {
        const test::AovError e =
            test::aovError(bench::aovPlanesOf(image.aov, k), *casters, bench::aovLightOf(settings.lights[k]), 1e-3);
        printVError(sceneName, kNames[k], e, image.nonFiniteValues);
    }
    std::fflush(stdout);
    return true;
}

bool vErrors(host::VulkanHost& host, const Options& o, std::string* error) {
    const scene::Scene tree = defaultTree(o.leaves), forest = embeddedForest(o.trees, o.leaves);
    const Crown treeCrown = middleCrown(tree), forestCrown = middleCrown(forest);
    // The lone tree: the default camera. The forest: its middle tree from higher up (37 degrees
    // down, 4.5 crown radii away), over the neighbours that would hide it from the tree's framing.
    const render::Camera treeView = render::defaultCamera(tree, float(o.size.width) / float(o.size.height));
    render::Camera forestView;
    forestView.target = forestCrown.centre;
    forestView.position = forestCrown.centre + 4.5f * forestCrown.radius() * glm::normalize(glm::vec3(0.45f, 0.8f, 0.55f));
    return vErrorsOf(host, o, tree, "tree", treeCrown, treeView.position, treeView.target, error) &&
           vErrorsOf(host, o, forest, "forest", forestCrown, forestView.position, forestView.target, error);
}

// ---- 2. each light type's pass against a depth-only shadow map of the same type ----

const ImageState kShaderConsumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                 VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};

// One recorded, submitted and timed frame of an instanced pass (GPU ns), -1 when anything failed.
double timePassFrame(host::VulkanHost& host, LightPass* pass, const LightPassFrame& frame) {
    return bench::submitAndTime(host, pass, [&](VkCommandBuffer cmd) { return recordLightPassFrame(pass, cmd, frame); });
}

LightDesc lightDescOf(const render::SceneLight& l, const Crown& crown) {
    LightDesc d;
    d.type = l.kind == canopy::LightType::Spot ? LightType::Spot : l.kind == canopy::LightType::Point ? LightType::Point
                                                                                                       : LightType::Directional;
    std::memcpy(d.direction, glm::value_ptr(l.direction), sizeof d.direction);
    std::memcpy(d.position, glm::value_ptr(l.position), sizeof d.position);
    // Far enough for the whole crown (the renderer's own rule reaches past the scene's corners).
    d.range = glm::distance(l.position, crown.centre) + 1.5f * crown.radius();
    d.outerConeDegrees = l.halfAngleDegrees;
    d.innerConeDegrees = 0.8f * l.halfAngleDegrees;
    return d;
}

// The depth pass's layers: Canopy's own layer matrices (world -> clip, perspective for the spot and
// the six cube faces of a point light: the same windows, near and far), so that both passes raster
// the same foliage into the same texels.
std::vector<glm::mat4> depthLayers(const LightCascadesInfo& info, LightType type) {
    std::vector<glm::mat4> layers;
    for (uint32_t c = 0; c < (type == LightType::Point ? 6u : 1u); ++c) layers.push_back(glm::make_mat4(info.cascades[c].worldToLight));
    return layers;
}

struct CostRow {
    LightType type;
    uint32_t layers = 1;
    std::vector<double> canopyNs, depthNs;
};

const char* typeName(LightType t) { return t == LightType::Spot ? "spot" : t == LightType::Point ? "point" : "directional"; }

bool printCosts(const Options& o, const bench::Foliage& tree, const std::vector<CostRow>& rows, std::string* error) {
    for (const CostRow& r : rows) {
        for (size_t i = 0; i < r.canopyNs.size(); ++i)
            if (!(r.canopyNs[i] > 0) || !(r.depthNs[i] > 0)) return (*error = std::string("a timed ") + typeName(r.type) + " pass failed"), false;
        std::printf("light_cost type=%s leaves=%u map=%u layers=%u masks=%s light_pass_ms=%.3f depth_pass_ms=%.3f "
                    "light_pass_vs_depth_pass=%.3f\n",
                    typeName(r.type), tree.leafCount, o.map, r.layers, o.masks ? "synthetic" : "none", bench::median(r.canopyNs) * 1e-6,
                    bench::median(r.depthNs) * 1e-6, bench::medianOfPairedRatios(r.canopyNs, r.depthNs));
    }
    for (const CostRow& r : rows)
        if (r.type != LightType::Directional)
            std::printf("%s: %s\n", r.type == LightType::Spot ? "spot_pass_vs_spot_shadow_map" : "point_pass_vs_cube_shadow_map",
                        bench::pairedText(bench::pairedRatios(r.canopyNs, r.depthNs)).c_str());
    std::fflush(stdout);
    return true;
}

// The crown's centre must land inside the depth pass's layer (clip x, y in [-w, w], z in [0, w]):
// else the two passes would not raster the same foliage.
bool framesCrown(const glm::mat4& worldToClip, const Crown& crown) {
    const glm::vec4 c = worldToClip * glm::vec4(crown.centre, 1.f);
    return c.w > 0.f && std::abs(c.x) <= c.w && std::abs(c.y) <= c.w && c.z >= 0.f && c.z <= c.w;
}

bool passCosts(host::VulkanHost& host, const Options& o, std::string* error) {
    bench::Foliage tree = bench::makeTree(o.leaves);
    if (o.masks) bench::addSyntheticMask(&tree.geometry);
    bench::ContextPtr context = bench::makeContext(host);
    if (!context) return (*error = "createContext failed"), false;
    FoliageMeshDesc meshDesc;
    meshDesc.arrays = tree.geometry.geometry();
    meshDesc.masks = tree.geometry.masks();
    FoliageMesh* rawMesh = nullptr;
    if (createFoliageMesh(context.get(), meshDesc, &rawMesh) != Result::Success) return (*error = "createFoliageMesh failed"), false;
    const test::FoliageMeshPtr mesh(rawMesh);
    const Crown crown = middleCrown(tree.scene);
    const float identity[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    FoliageDraw draw;
    draw.mesh = mesh.get();
    draw.instanceCount = 1;
    draw.transforms = identity;
    bench::HostPasses depth(host, tree, o.masks);
    depth.setMapSize(o.map);
    const float opacity = bench::meanOpacity(tree.geometry);
    const render::SceneLight lights[3] = {directional(), spotBelow(crown, 0.f), pointInside(crown)};
    std::vector<CostRow> rows;
    std::vector<test::LightPassPtr> passes;
    std::vector<LightPassFrame> frames;
    std::vector<std::vector<glm::mat4>> layers;
    for (const render::SceneLight& l : lights) {
        InstancedLightPassDesc desc;
        desc.width = desc.height = o.map;
        desc.cascadeCount = 1;
        desc.maxInstances = 1;
        desc.fit = LightPassDesc{}.fit;  // the single-tree default: fitted to the foliage
        desc.lightType = lightDescOf(l, crown).type;
        LightPass* rawPass = nullptr;
        if (createInstancedLightPass(context.get(), desc, &rawPass) != Result::Success)
            return (*error = "createInstancedLightPass failed"), false;
        passes.emplace_back(rawPass);
        LightPassFrame frame;
        frame.light = lightDescOf(l, crown);
        frame.draws = &draw;
        frame.drawCount = 1;
        frame.consumer = kShaderConsumer;
        frames.push_back(frame);
        if (!(timePassFrame(host, rawPass, frame) > 0)) return (*error = "the first light pass failed"), false;
        layers.push_back(depthLayers(lightCascadesInfo(rawPass), desc.lightType));
        if (desc.lightType != LightType::Point && !framesCrown(layers.back()[0], crown))
            return (*error = std::string("the ") + typeName(desc.lightType) + " layer's matrix does not frame the crown"), false;
        rows.push_back({desc.lightType, uint32_t(layers.back().size()), {}, {}});
    }
    const auto depthRun = [&](size_t k, uint64_t* fragments = nullptr) {
        std::vector<const float*> matrices;
        for (const glm::mat4& m : layers[k]) matrices.push_back(glm::value_ptr(m));
        return depth.runLayers(bench::kDepthPass, matrices, opacity, fragments);
    };
    // Every depth pass must raster the foliage (an occlusion query over its layers): a cube face
    // set or window that missed the tree would make the comparison meaningless.
    for (size_t k = 0; k < rows.size(); ++k) {
        uint64_t fragments = 0;
        if (!(depthRun(k, &fragments) > 0) || fragments < uint64_t(o.map) * o.map / 100)
            return (*error = std::string("the ") + typeName(rows[k].type) + " depth pass drew " + std::to_string(fragments) +
                             " fragments: its layers miss the foliage"),
                   false;
    }
    for (uint32_t w = 0; w < o.warmup; ++w)
        for (size_t k = 0; k < rows.size(); ++k) timePassFrame(host, passes[k].get(), frames[k]), depthRun(k);
    for (uint32_t rep = 0; rep < o.reps; ++rep)
        for (size_t k = 0; k < rows.size(); ++k) {
            // Interleaved, order alternating, so drift (other load) hits both alike.
            if (rep % 2 == 0) rows[k].canopyNs.push_back(timePassFrame(host, passes[k].get(), frames[k]));
            rows[k].depthNs.push_back(depthRun(k));
            if (rep % 2 == 1) rows[k].canopyNs.push_back(timePassFrame(host, passes[k].get(), frames[k]));
        }
    return printCosts(o, tree, rows, error);
}

// ---- 3. the frame against the number of lights ----

// Light k of the mixed set: the sun, then spot and point lights alternating; the spots below-side at
// a new azimuth each, the points inside the crown, then outside it at new azimuths.
render::SceneLight mixedLight(uint32_t k, const Crown& crown) {
    if (k == 0) return directional();
    if (k % 2 == 1) return spotBelow(crown, 90.f * float(k / 2));
    return k == 2 ? pointInside(crown) : pointOutside(crown, 40.f + 120.f * float(k / 2));
}

std::string kindsOf(const std::vector<render::SceneLight>& lights) {
    std::string kinds;
    for (const render::SceneLight& l : lights)
        kinds += std::string(kinds.empty() ? "" : "+") + (l.kind == canopy::LightType::Spot ? "s" : l.kind == canopy::LightType::Point ? "p" : "d");
    return kinds;
}

bool frameTimes(host::VulkanHost& host, const Options& o, std::string* error) {
    const scene::Scene tree = defaultTree(o.leaves);
    const Crown crown = middleCrown(tree);
    const std::vector<uint32_t>& counts = o.counts;
    std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
    for (uint32_t n : counts) {
        render::RenderSettings s;
        s.width = o.frameSize.width;
        s.height = o.frameSize.height;
        s.lightMapSize = o.frameMap;
        for (uint32_t k = 0; k < n; ++k) s.lights.push_back(mixedLight(k, crown));
        renderers.push_back(render::SceneRenderer::create(host, tree, s, error));
        if (!renderers.back()) return false;
    }
    const size_t n = counts.size();
    std::vector<bench::FrameTimes> times(n);
    for (uint32_t rep = 0; rep < o.frameReps; ++rep)
        for (size_t k = 0; k < n; ++k) {
            const size_t c = rep % 2 ? n - 1 - k : k;  // interleaved: drift lands on every count alike
            if (!bench::timeFrames(*renderers[c], o.frames, &times[c], error)) return false;
        }
    for (size_t c = 0; c < n; ++c)
        std::printf("lights_frame lights=%u kinds=%s size=%ux%u map=%u light_pass_ms=%.3f main_pass_ms=%.3f frame_ms=%.3f "
                    "frame_vs_one_light=%.3f\n",
                    counts[c], kindsOf(renderers[c]->settings().lights).c_str(), o.frameSize.width, o.frameSize.height, o.frameMap,
                    bench::median(times[c].light), bench::median(times[c].main), bench::median(times[c].total),
                    bench::medianOfPairedRatios(times[c].total, times[0].total));
    std::fflush(stdout);
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    return bench::runTool<Options>("canopy_lights_figures", argc, argv, parseArgs,
                                   [](host::VulkanHost& host, const Options& o, std::string* error) {
        std::printf("lights_scene leaves=%u forest_trees=%u size=%ux%u map=%u frame_size=%ux%u frame_map=%u reps=%u model=%s\n",
                    o.leaves, o.trees, o.size.width, o.size.height, o.map, o.frameSize.width, o.frameSize.height, o.frameMap, o.reps,
                    render::modelName(render::RenderSettings{}.model));
        const auto part = [&](const char* name) { return o.only.empty() || o.only == name; };
        return (!part("v") || vErrors(host, o, error)) && (!part("cost") || passCosts(host, o, error)) &&
               (!part("frame") || frameTimes(host, o, error));
    });
}
