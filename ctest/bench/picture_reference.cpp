// canopy_picture: the picture a user sees against the light that really arrives (issue 23 item 2,
// docs/picture.md). A scene (--scene: the embedded procedural tree and its ground, `canopy render`'s
// defaults; the birch; the Quaternius tree; a patch of the embedded forest) is rendered by the sample
// renderer with Canopy and with the baseline, and by the reference path tracer
// (ctest/reference/path_tracer.h: thin leaves with diffuse R = C and T = t C, t the leaf transparency,
// C the base colour factor x texture x COLOR_0 (ctest/path_scene.h), full multiple scattering, the
// sun and the uniform sky of the renderer's light colour and ambient) through the same pixel centres.
//
//   canopy_picture [--scene default|birch|quaternius|forest] [--width W --height H] [--leaves N --seed S]
//                  [--spp N] [--threads N] [--depth N] [--splits] [--shading-normals] [--bake-resolution N]
//                  [--match-distance D] [--exr OUT.exr] [--flip-dir DIR] [--flip]
//                  [--leaf-model paper|physical] [--crown-terms LIST] [--peers LIST|all] [--peer-map-size N]
//                  [--peer-leaf paper|physical]
//
// The birch and the Quaternius tree (ctest/data, found through CANOPY_ASSETS_DIR or the source tree)
// have no ground: a square receiver of the procedural ground's colour, four times the tree's widest
// extent across, is put under them at the tree's lowest point. The forest patch is four trees of
// the embedded forest (scene::makeProceduralForest: three assets, 6 m apart) on its ground.
//
// --leaf-model and --crown-terms (a comma list of scatter, transmission, sky, bounce, lists, neighbours, or none) choose Canopy's
// leaf and the physical leaf's scattered-light terms (RenderSettings::leafModel, crownScatter,
// crownTransmission, skyOcclusion; default: the renderer's, physical with all three).
//
// Pixels are compared where the renderer's AOV P and the path tracer's first hit agree within D
// (default 0.02 m), in classes from the AOV: foliage, foliage_dark (foliage whose AOV V < 0.1), wood
// (occluders), ground_under_crown (receivers with foliage or wood straight above), ground_shadowed
// (receivers whose ray to the sun meets a leaf or wood: the crown's shadow) and open_ground (the
// other receivers). The two ground classes under the tree overlap.
// Luminance is Rec. 709 of the linear colour. Printed, one line each:
//   picture scene=... leaves=N image=WxH spp=N depth=N matched=M pixels=P reference_s=X
//   picture_lobes normal=plane|shading
//       what the reference's leaves and surfaces scatter about: each triangle's plane (the physical
//       thin leaf, the default) or, with --shading-normals, the meshes' NORMAL interpolated
//       (ctest/reference/path_tracer.h PathShadingNormal: as a renderer that honours NORMAL shades);
//   picture_frame shading=S terms=T gpu_ms=X
//       the renderer's GPU time of that frame (one frame: indicative; the report's frame-time
//       sections are the paired measurement);
//   picture_noise class=C pixels=N reference_noise=X mean_reference=X
//       the reference's own relative error: the relative MAE between its two halves (each spp / 2)
//       over 2, which is what the full reference's error is for independent Gaussian noise;
//   picture_error shading=S terms=T class=C pixels=N rel_mae=X mean_ratio=X
//       relative MAE (sum |Y - Y_ref| / sum Y_ref) and mean luminance over the reference's: for
//       canopy and baseline, complete against sun + sky; with --splits also ambient against the sky
//       pass and direct against the sun pass;
//   picture_single_scatter class=C sun_after_one_event=X
//       the part of the sun's light that reaches the camera after one scattering event (the rest
//       was reflected or transmitted by other surfaces first);
//   picture_single_scatter_sky class=C sky_after_one_event=X
//       (--splits) the same for the sky: the part a bake's open sky alone would give;
//   picture_budget class=C sky_part=X sun_part=X exact_first_scatter=X foliage_mae_part=X
//       (--splits) where Canopy's complete error comes from, each over the class's complete reference
//       luminance: sum |ambient - sky pass| and sum |direct - sun pass| (their sum bounds the complete
//       picture's relative MAE, which is smaller where the two cancel); the complete picture's relative
//       MAE with Canopy's first-scatter sun (its direct term with every crown term off: V's) replaced by
//       the reference's single-scattering pass, i.e. with V exact at every pixel: what no bounce term
//       can remove is the rest; and the class's sum |complete - reference| over the foliage's reference
//       luminance (for foliage_dark: its part of the foliage's relative MAE).
// --peers (a comma list of canopy_peers methods, or all; ctest/bench/picture_peers.h): each method's V in
// the baseline's shading, the baseline's ambient + its unshadowed sun x the peer's V at the AOV's
// position, from the peer's own light pass at --peer-map-size (default the baseline's shadow map's),
// then the ray cast's V in the same shading (shading=exact_v). Printed:
//   picture_peer_check composed=baseline_v pixels=N max_abs=X rel_mae=X
//       the baseline's own V (its AOV) composed against the picture it rendered: the composition's own error;
//   picture_peers map=N points=N occluder_map_ms=X leaf=paper|physical
//       the peers' leaf (--peer-leaf; default --leaf-model's): paper, its transparency passes the sun
//       straight (canopy_peers' setting); physical, only the alpha mask's holes do, as in the reference
//       (the transparency is the lamina's diffuse transmission there, which no V carries);
//   picture_peer_frame shading=peer_M light_pass_ms=X lookup_ms=X frame_ms=X
//       the peer's light pass(es) and its lookup at every covered pixel (GPU, median of 5; the temporal
//       hashed map one frame's), frame_ms their sum: no main pass, no occluder map;
//   picture_error shading=peer_M|exact_v terms=complete (and, with --splits, direct) ...
//   picture_peer_shift shading=S class=C pixels=N rel_diff_to_baseline=X
//       sum |Y - Y_baseline| / sum Y_baseline: how far the V moves the baseline's own picture.
// --exr writes the pictures (linear, top row first) for a look: channels canopy.{R,G,B} and
// baseline.{R,G,B} (complete), sun.{R,G,B} and sky.{R,G,B} (the reference's passes, their sum the
// picture) and class (the bits of the classes above, 0 unmatched).
// --flip-dir writes the same as one RGB EXR per picture, for FLIP (ctest/flip/picture_flip.py):
// reference_{complete,ambient,direct}.exr (sun + sky, sky, sun), reference_half_{a,b}.exr (the two
// independent halves' sun + sky: FLIP between them is the reference's own), {canopy,baseline}_TERMS.exr
// for every shading rendered, {peer_M,exact_v}_TERMS.exr with --peers, class.exr (the class bits in R, G and B).
// --flip runs ctest/flip/picture_flip.py on them (in a temporary folder without --flip-dir) and
// relays its lines: picture_flip shading=S terms=T class=C pixels=N mean_flip=X (LDR-FLIP on the
// PNG's tone map; shading=reference_halves: the reference's own, between its two halves).
// Deterministic per seed. A measurement tool: the smoke test checks the form of the lines only.
#include <CLI/CLI.hpp>
#include <canopy/exr.h>
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "aov_reference.h"
#include "bench_common.h"
#include "path_scene.h"
#include "path_tracer.h"
#include "picture_peers.h"
#include "scene_bake.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Options {
    std::string scene = "default";
    uint32_t width = 240, height = 180, leaves = 0, seed = 1, spp = 64, threads = 2, depth = 12, bakeResolution = 256;
    bool splits = false, flip = false, shadingNormals = false;
    float matchDistance = 0.02f;
    std::string exrPath, flipDir;
    std::vector<std::string> peers;  // --peers: canopy_peers methods in the baseline's shading (picture_peers.h)
    uint32_t peerMapSize = 0;        // --peer-map-size (0: the baseline's shadow map size)
    std::string peerLeaf;            // --peer-leaf paper|physical (empty: the renderer's leaf model)
    render::RenderSettings shading;  // --leaf-model, --crown-terms: the renderer's defaults unless given
};

// --crown-terms: which of the physical leaf's scattered-light terms are on.
bool parseCrownTerms(const std::string& list, Options* o) {
    std::string unknown;
    if (render::setCrownTerms(list, &o->shading, &unknown)) return true;
    std::fprintf(stderr, "canopy_picture: error: --crown-terms %s: '%s' is not scatter, transmission, sky, bounce, lists, neighbours or none\n", list.c_str(),
                 unknown.c_str());
    return false;
}

// FLIP (ctest/flip/picture_flip.py) runs in the venv scripts/install-deps makes; CANOPY_FLIP_PYTHON
// names another Python that has flip_evaluator and numpy.
std::string flipPython() {
    const char* python = std::getenv("CANOPY_FLIP_PYTHON");
    return python && *python ? python : CANOPY_FLIP_PYTHON;
}

// Refused before the minutes of rendering, not after them: what CLI11's checks cannot say.
bool checkOptions(const Options& o) {
    if (o.spp % 2) return std::fprintf(stderr, "canopy_picture: error: --spp %u: must be even (two halves)\n", o.spp), false;
    const std::filesystem::path folder = std::filesystem::path(o.exrPath).parent_path();
    if (!o.exrPath.empty() && !folder.empty() && !std::filesystem::is_directory(folder))
        return std::fprintf(stderr, "canopy_picture: error: --exr %s: no folder %s\n", o.exrPath.c_str(), folder.string().c_str()), false;
    if (!o.flipDir.empty() && !std::filesystem::is_directory(o.flipDir))
        return std::fprintf(stderr, "canopy_picture: error: --flip-dir %s: no such folder\n", o.flipDir.c_str()), false;
    if (o.flip && access(flipPython().c_str(), X_OK) != 0)
        return std::fprintf(stderr, "canopy_picture: error: --flip: no Python at %s (scripts/install-deps makes the venv; or set CANOPY_FLIP_PYTHON)\n",
                            flipPython().c_str()),
               false;
    return true;
}

// 0: parsed, go on; otherwise the exit status (0 after --help, CLI11's for a refused option).
int parseArgs(int argc, char** argv, Options* o) {
    CLI::App app{"canopy_picture: Canopy's and the baseline's picture against a path-traced reference, per class (docs/picture.md)"};
    app.add_option("--scene", o->scene, "default (the embedded tree), birch, quaternius (ctest/data) or forest (a patch of 4 trees)")
        ->check(CLI::IsMember({"default", "birch", "quaternius", "forest"}))->capture_default_str();
    app.add_option("--width", o->width, "image width")->check(CLI::Range(8u, 8192u))->capture_default_str();
    app.add_option("--height", o->height, "image height")->check(CLI::Range(8u, 8192u))->capture_default_str();
    app.add_option("--leaves", o->leaves, "default, forest: leaves per tree (0 = the scene's own: 4000, 2000)")
        ->check(CLI::Range(0u, 2000000u))->capture_default_str();
    app.add_option("--seed", o->seed, "procedural trees' seed, and the path tracer's")->capture_default_str();
    app.add_option("--spp", o->spp, "path-traced samples per pixel (even: two halves)")->check(CLI::Range(2u, 1000000u))->capture_default_str();
    app.add_option("--threads", o->threads, "path tracer threads")->check(CLI::Range(1u, 64u))->capture_default_str();
    app.add_option("--depth", o->depth, "scattering events per path")->check(CLI::Range(1u, 100000u))->capture_default_str();
    app.add_flag("--shading-normals", o->shadingNormals,
                 "the reference's lobes follow the meshes' NORMAL (as renderers that honour it do) instead of each triangle's plane");
    app.add_flag("--splits", o->splits, "also ambient only against the sky pass and direct only against the sun pass");
    app.add_option("--bake-resolution", o->bakeResolution, "Canopy's render-time bake N")->check(CLI::Range(16u, 4096u))->capture_default_str();
    app.add_option("--match-distance", o->matchDistance, "metres between the AOV's P and the first hit for a pixel to count")
        ->check(CLI::Range(1e-6f, 10.f))->capture_default_str();
    app.add_option("--exr", o->exrPath, "write the pictures and classes to OUT.exr (multi-channel)");
    app.add_option("--flip-dir", o->flipDir, "write one RGB EXR per picture and class.exr into DIR (an existing folder), for FLIP");
    app.add_flag("--flip", o->flip, "mean FLIP per class (ctest/flip/picture_flip.py on those pictures; a temporary folder without --flip-dir)");
    std::string leafModel, crownTerms, peers;
    app.add_option("--peers", peers, "each canopy_peers method's V in the baseline's shading: a comma list of its names, or all (docs/picture.md)");
    app.add_option("--peer-map-size", o->peerMapSize, "the peers' map size (0: the baseline's shadow map's)")
        ->check(CLI::Range(0u, 8192u))->capture_default_str();
    app.add_option("--peer-leaf", o->peerLeaf,
                   "the peers' leaf: paper (its transparency passes the sun straight, as canopy_peers) or physical (only the "
                   "alpha mask's holes do); default: --leaf-model's")
        ->check(CLI::IsMember({"paper", "physical"}));
    app.add_option("--leaf-model", leafModel, "Canopy's leaf: physical (the default) or paper")->check(CLI::IsMember({"paper", "physical"}));
    app.add_option("--crown-terms", crownTerms, "the physical leaf's scattered-light terms: a comma list of scatter, transmission, sky, bounce, lists, neighbours, or none");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int status = app.exit(e);
        return status != 0 ? status : -1;  // -1: --help, printed; exit 0
    }
    if (!leafModel.empty()) render::leafModelFromName(leafModel, &o->shading.leafModel);  // a member of the two names
    if (!crownTerms.empty() && !parseCrownTerms(crownTerms, o)) return 2;
    std::string peerError;
    if (!peers.empty() && !picture::parsePeerList(peers, &o->peers, &peerError))
        return std::fprintf(stderr, "canopy_picture: error: --peers %s: %s\n", peers.c_str(), peerError.c_str()), 2;
    return checkOptions(*o) ? 0 : 2;
}

double luminance(const glm::dvec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// ---- the scenes ----

std::filesystem::path assetPath(const char* relative) {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return std::filesystem::path(dir ? dir : CANOPY_PICTURE_ASSETS_DIR) / relative;
}

// A receiver square under a loaded tree (which has none): the procedural ground's colour, at the
// tree's lowest point, four times its widest horizontal extent across.
void addGround(scene::Scene& s) {
    glm::vec3 lo, hi;
    s.boundsAll(&lo, &hi);
    const glm::vec2 centre(0.5f * (lo.x + hi.x), 0.5f * (lo.z + hi.z));
    const float half = 2.f * std::max(hi.x - lo.x, hi.z - lo.z);
    scene::Material ground;
    ground.name = "picture ground";
    ground.baseColor = glm::vec4(0.35f, 0.33f, 0.28f, 1.f);
    s.materials.push_back(ground);
    scene::Primitive g;
    g.name = "ground";
    g.surface = scene::SurfaceClass::Receiver;
    g.classReason = "canopy_picture's ground";
    g.material = int(s.materials.size() - 1);
    g.positions = {{centre.x - half, lo.y, centre.y - half}, {centre.x - half, lo.y, centre.y + half},
                   {centre.x + half, lo.y, centre.y + half}, {centre.x + half, lo.y, centre.y - half}};
    g.normals.assign(4, glm::vec3(0.f, 1.f, 0.f));
    g.texcoords = {{0.f, 0.f}, {0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}};
    g.indices = {0, 1, 2, 0, 2, 3};
    s.primitives.push_back(std::move(g));
}

bool loadTree(const std::filesystem::path& path, scene::Scene* out, std::string* error) {
    if (!std::filesystem::is_regular_file(path))
        return (*error = path.string() + ": no such file (set CANOPY_ASSETS_DIR to the folder holding it)"), false;
    if (gltf::loadScene(path.string(), gltf::LoadOptions{}, out, error) != Result::Success) return false;
    if (!out->hasFoliage()) return (*error = path.string() + ": the scene has no foliage"), false;
    if (!out->hasReceivers()) addGround(*out);
    return true;
}

bool makeScene(const Options& o, scene::Scene* out, std::string* error) {
    if (o.scene == "birch") return loadTree(assetPath("birch/scene.gltf"), out, error);
    if (o.scene == "quaternius") return loadTree(assetPath("quaternius-commontree1/CommonTree_1.gltf"), out, error);
    if (o.scene == "forest") {
        scene::ProceduralForestParams params;
        params.treeCount = 4;
        params.seed = o.seed;
        params.tree.leafCount = o.leaves > 0 ? o.leaves : 2000;
        *out = scene::makeProceduralForest(params);
        return true;
    }
    scene::ProceduralTreeParams params;
    if (o.leaves > 0) params.leafCount = o.leaves;
    params.seed = o.seed;
    *out = scene::makeProceduralTree(params);
    return true;
}

// ---- the reference ----

// The four passes of the reference (sun and sky, two halves each) and the single-scattering sun.
struct ReferenceImages {
    std::vector<glm::dvec3> sun[2], sky[2], sunOnce, skyOnce;  // skyOnce: --splits only
    double seconds = 0.0;
    glm::dvec3 sunAt(size_t i) const { return 0.5 * (sun[0][i] + sun[1][i]); }
    glm::dvec3 skyAt(size_t i) const { return 0.5 * (sky[0][i] + sky[1][i]); }
};

ReferenceImages renderReference(const test::PathScene& scene, const reference::PathCamera& camera,
                                const render::RenderSettings& settings, const Options& o) {
    reference::PathLights lights;
    lights.sunDirection = glm::dvec3(settings.lightDirection);
    lights.sunIrradiance = kPi * glm::dvec3(settings.lightColor);  // Canopy shades a lit Lambert surface C * colour * cos
    lights.skyRadiance = glm::dvec3(settings.ambientColor);
    reference::PathSettings path;
    path.maxDepth = o.depth;
    const reference::PathTracer tracer(*scene.geometry, scene.surfaces, lights, path, scene.tint, scene.shadingNormal);
    reference::PathSettings once = path;
    once.maxDepth = 1;
    const reference::PathTracer single(*scene.geometry, scene.surfaces, lights, once, scene.tint, scene.shadingNormal);
    const auto start = std::chrono::steady_clock::now();
    ReferenceImages r;
    const uint32_t half = o.spp / 2;
    for (uint32_t h = 0; h < 2; ++h) {
        r.sun[h] = reference::renderPass(tracer, camera, reference::PathPass::Sun, half, 2ull * o.seed + h, o.threads);
        r.sky[h] = reference::renderPass(tracer, camera, reference::PathPass::Sky, half, 2ull * o.seed + h, o.threads);
    }
    r.sunOnce = reference::renderPass(single, camera, reference::PathPass::Sun, half, 2ull * o.seed + 7, o.threads);
    if (o.splits) r.skyOnce = reference::renderPass(single, camera, reference::PathPass::Sky, half, 2ull * o.seed + 9, o.threads);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

// ---- classes ----

enum PixelClass { kFoliage, kFoliageDark, kWood, kGroundUnderCrown, kGroundShadowed, kOpenGround, kClassCount };
const char* const kClassNames[kClassCount] = {"foliage", "foliage_dark", "wood", "ground_under_crown", "ground_shadowed",
                                              "open_ground"};
constexpr uint32_t kUnmatched = 0;
uint32_t bit(PixelClass c) { return 1u << c; }

// Each pixel's classes (a bit each) from the AOV where the reference's first hit is the AOV's P
// (within the match distance), else kUnmatched. A pixel may be in several: foliage_dark pixels are
// foliage too; ground_under_crown (foliage or wood straight above) and ground_shadowed (the sun's
// ray meets a leaf or wood) overlap; open_ground is the ground in neither.
std::vector<uint32_t> classify(const render::AovImages& aov, const test::PathScene& scene, const reference::PathCamera& camera,
                          const glm::dvec3& sunDirection, double matchDistance) {
    std::vector<uint32_t> classes(size_t(aov.width) * aov.height, kUnmatched);
    for (uint32_t y = 0; y < aov.height; ++y)
        for (uint32_t x = 0; x < aov.width; ++x) {
            const size_t i = size_t(y) * aov.width + x;
            const int surface = int(std::lround(aov.surfaceClass(x, y)));
            const glm::dvec3 p(aov.position[i * 4], aov.position[i * 4 + 1], aov.position[i * 4 + 2]);
            reference::Hit hit;
            if (surface < 1 || surface > 3 || !scene.geometry->nearest(camera.position, camera.rayThrough(x, y), 0.0, INFINITY, &hit) ||
                glm::length(camera.position + hit.t * camera.rayThrough(x, y) - p) > matchDistance)
                continue;
            if (surface == 1) classes[i] = bit(kFoliage) | (aov.v(x, y) < 0.1f ? bit(kFoliageDark) : 0u);
            if (surface == 2) classes[i] = bit(kWood);
            if (surface == 3) {
                reference::Hit blocker;
                const bool covered = scene.geometry->nearest(p, glm::dvec3(0.0, 1.0, 0.0), 1e-3, INFINITY, &blocker);
                const bool shadowed = scene.geometry->nearest(p, -glm::normalize(sunDirection), 1e-3, INFINITY, &blocker);
                classes[i] = (covered ? bit(kGroundUnderCrown) : 0u) | (shadowed ? bit(kGroundShadowed) : 0u);
                if (!covered && !shadowed) classes[i] = bit(kOpenGround);
            }
        }
    return classes;
}


// ---- figures ----

struct Sums {
    size_t pixels = 0;
    double absolute = 0.0, rendered = 0.0, reference = 0.0;
};

template <typename Rendered, typename Truth>
Sums compare(const std::vector<uint32_t>& classes, int wanted, Rendered rendered, Truth truth) {
    Sums s;
    for (size_t i = 0; i < classes.size(); ++i) {
        if (!(classes[i] & (1u << wanted))) continue;
        const double a = rendered(i), b = truth(i);
        ++s.pixels;
        s.absolute += std::abs(a - b);
        s.rendered += a;
        s.reference += b;
    }
    return s;
}

double ratio(double a, double b) { return b > 0.0 ? a / b : 0.0; }

struct Shading {
    render::Lighting lighting;
    render::Terms terms;
    bool firstScatterOnly = false;  // every crown term off: the physical leaf's direct term is V's alone
};

// The renderer's frame for `shading`: its colour and AOVs, then `kTimedFrames` more, timed, without
// readback: `gpuMs` is their median GPU time (light pass + depth pass + main pass).
constexpr int kTimedFrames = 5;
bool renderShading(host::VulkanHost& host, const scene::Scene& scene, render::RenderSettings settings, const Shading& shading,
                   render::RenderedImage* image, render::Camera* camera, double* gpuMs, std::string* error) {
    settings.lighting = shading.lighting;
    settings.terms = shading.terms;
    settings.aovs = true;
    std::string unusedUnknown;
    if (shading.firstScatterOnly) render::setCrownTerms("none", &settings, &unusedUnknown);
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(host, scene, settings, error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, error) || !renderer->renderFrame(frame, image, nullptr, error)) return false;
    *camera = frame.camera;
    if (image->nonFiniteValues > 0) return (*error = std::to_string(image->nonFiniteValues) + " non-finite values in the frame"), false;
    frame.timed = true;
    frame.readBack = false;
    std::vector<double> ms;
    for (int k = 0; k < kTimedFrames; ++k) {
        render::FrameTiming timing;
        if (!renderer->renderFrame(frame, nullptr, &timing, error)) return false;
        ms.push_back(timing.totalNs() * 1e-6);
    }
    std::nth_element(ms.begin(), ms.begin() + kTimedFrames / 2, ms.end());
    *gpuMs = ms[kTimedFrames / 2];
    return true;
}

// picture_error lines of one picture (`colourAt`: its linear colour at pixel i) against the
// reference's passes that `terms` names.
template <typename ColourAt>
void printErrorRows(const std::string& shading, render::Terms terms, ColourAt colourAt, const std::vector<uint32_t>& classes,
                    const ReferenceImages& ref) {
    auto rendered = [&](size_t i) { return luminance(colourAt(i)); };
    auto truth = [&](size_t i) {
        const glm::dvec3 sun = ref.sunAt(i), sky = ref.skyAt(i);
        return luminance(terms == render::Terms::Ambient ? sky : terms == render::Terms::Direct ? sun : sun + sky);
    };
    for (int c = 0; c < kClassCount; ++c) {
        const Sums s = compare(classes, c, rendered, truth);
        std::printf("picture_error shading=%s terms=%s class=%s pixels=%zu rel_mae=%.4f mean_ratio=%.4f\n", shading.c_str(),
                    render::termsName(terms), kClassNames[c], s.pixels, ratio(s.absolute, s.reference), ratio(s.rendered, s.reference));
    }
}

void printErrors(const Shading& shading, const render::RenderedImage& image, const std::vector<uint32_t>& classes,
                 const ReferenceImages& ref) {
    printErrorRows(
        render::lightingName(shading.lighting), shading.terms,
        [&](size_t i) { return glm::dvec3(image.rgba[i * 4], image.rgba[i * 4 + 1], image.rgba[i * 4 + 2]); }, classes, ref);
}

void printReferenceFigures(const std::vector<uint32_t>& classes, const ReferenceImages& ref) {
    for (int c = 0; c < kClassCount; ++c) {
        const Sums halves = compare(
            classes, c, [&](size_t i) { return luminance(ref.sun[0][i] + ref.sky[0][i]); },
            [&](size_t i) { return luminance(ref.sun[1][i] + ref.sky[1][i]); });
        const Sums full = compare(
            classes, c, [&](size_t i) { return luminance(ref.sunAt(i) + ref.skyAt(i)); }, [](size_t) { return 0.0; });
        std::printf("picture_noise class=%s pixels=%zu reference_noise=%.4f mean_reference=%.4f\n", kClassNames[c], halves.pixels,
                    0.5 * ratio(halves.absolute, 0.5 * (halves.rendered + halves.reference)), ratio(full.rendered, double(full.pixels)));
    }
    for (int c = 0; c < kClassCount; ++c) {
        const Sums once = compare(
            classes, c, [&](size_t i) { return luminance(ref.sunOnce[i]); }, [&](size_t i) { return luminance(ref.sunAt(i)); });
        std::printf("picture_single_scatter class=%s sun_after_one_event=%.4f\n", kClassNames[c], ratio(once.rendered, once.reference));
    }
    // The sky's share that arrives after one event: what Eq. 3's open sky can give, the rest is leaf-to-leaf light.
    for (int c = 0; c < kClassCount && !ref.skyOnce.empty(); ++c) {
        const Sums once = compare(
            classes, c, [&](size_t i) { return luminance(ref.skyOnce[i]); }, [&](size_t i) { return luminance(ref.skyAt(i)); });
        std::printf("picture_single_scatter_sky class=%s sky_after_one_event=%.4f\n", kClassNames[c], ratio(once.rendered, once.reference));
    }
}

// picture_budget (--splits): `images` are the shadings of run() in their order (Canopy complete,
// baseline complete, Canopy ambient, baseline ambient, Canopy direct, baseline direct), `firstScatter`
// Canopy's direct term with every crown term off.
void printBudget(const std::vector<render::RenderedImage>& images, const render::RenderedImage& firstScatter,
                 const std::vector<uint32_t>& classes, const ReferenceImages& ref) {
    const auto at = [](const render::RenderedImage& image, size_t i) {
        return luminance(glm::dvec3(image.rgba[i * 4], image.rgba[i * 4 + 1], image.rgba[i * 4 + 2]));
    };
    const auto truth = [&](size_t i) { return luminance(ref.sunAt(i) + ref.skyAt(i)); };
    const double foliageReference = compare(classes, kFoliage, [&](size_t i) { return at(images[0], i); }, truth).reference;
    for (int c = 0; c < kClassCount; ++c) {
        const Sums complete = compare(classes, c, [&](size_t i) { return at(images[0], i); }, truth);
        const Sums sky = compare(classes, c, [&](size_t i) { return at(images[2], i); }, [&](size_t i) { return luminance(ref.skyAt(i)); });
        const Sums sun = compare(classes, c, [&](size_t i) { return at(images[4], i); }, [&](size_t i) { return luminance(ref.sunAt(i)); });
        const Sums exactV = compare(
            classes, c, [&](size_t i) { return at(images[0], i) - at(firstScatter, i) + luminance(ref.sunOnce[i]); }, truth);
        std::printf("picture_budget class=%s sky_part=%.4f sun_part=%.4f exact_first_scatter=%.4f foliage_mae_part=%.4f\n", kClassNames[c],
                    ratio(sky.absolute, complete.reference), ratio(sun.absolute, complete.reference),
                    ratio(exactV.absolute, complete.reference), ratio(complete.absolute, foliageReference));
    }
}

// --exr: the complete pictures of Canopy and the baseline, the reference's passes and the classes.
bool writePictures(const std::string& path, const std::vector<render::RenderedImage>& images, const ReferenceImages& ref,
                   const std::vector<uint32_t>& classes, uint32_t width, uint32_t height, std::string* error) {
    const char* const names[] = {"canopy.R", "canopy.G", "canopy.B", "baseline.R", "baseline.G", "baseline.B", "sun.R",
                                 "sun.G",    "sun.B",    "sky.R",    "sky.G",      "sky.B",      "class"};
    constexpr uint32_t kChannels = 13;
    std::vector<float> data(size_t(width) * height * kChannels);
    for (size_t i = 0; i < classes.size(); ++i) {
        float* out = &data[i * kChannels];
        const glm::dvec3 sun = ref.sunAt(i), sky = ref.skyAt(i);
        for (int c = 0; c < 3; ++c) {
            out[c] = images[0].rgba[i * 4 + size_t(c)];
            out[3 + c] = images[1].rgba[i * 4 + size_t(c)];
            out[6 + c] = float(sun[c]);
            out[9 + c] = float(sky[c]);
        }
        out[12] = float(classes[i]);
    }
    return exr::writeExr(path, width, height, kChannels, data.data(), names, error) == Result::Success;
}

// DIR/NAME.exr: one RGB picture (FLIP reads three channels), `colourAt` its colour at pixel i.
template <typename ColourAt>
bool writeRgbExr(const std::string& dir, const std::string& name, uint32_t width, uint32_t height, ColourAt colourAt, std::string* error) {
    const char* const names[] = {"R", "G", "B"};
    std::vector<float> data(size_t(width) * height * 3);
    for (size_t i = 0; i < size_t(width) * height; ++i) {
        const glm::dvec3 c = colourAt(i);
        for (int k = 0; k < 3; ++k) data[i * 3 + size_t(k)] = float(c[k]);
    }
    return exr::writeExr((std::filesystem::path(dir) / (name + ".exr")).string(), width, height, 3, data.data(), names, error) ==
           Result::Success;
}

// --flip-dir: one RGB EXR per picture, and the classes.
bool writeFlipPictures(const std::string& dir, const std::vector<Shading>& shadings, const std::vector<render::RenderedImage>& images,
                       const ReferenceImages& ref, const std::vector<uint32_t>& classes, uint32_t width, uint32_t height,
                       std::string* error) {
    auto write = [&](const std::string& name, auto colourAt) { return writeRgbExr(dir, name, width, height, colourAt, error); };
    bool ok = write("class", [&](size_t i) { return glm::dvec3(double(classes[i])); }) &&
              write("reference_complete", [&](size_t i) { return ref.sunAt(i) + ref.skyAt(i); }) &&
              write("reference_ambient", [&](size_t i) { return ref.skyAt(i); }) &&
              write("reference_direct", [&](size_t i) { return ref.sunAt(i); }) &&
              write("reference_half_a", [&](size_t i) { return ref.sun[0][i] + ref.sky[0][i]; }) &&
              write("reference_half_b", [&](size_t i) { return ref.sun[1][i] + ref.sky[1][i]; });
    for (size_t k = 0; ok && k < shadings.size(); ++k)
        ok = write(std::string(render::lightingName(shadings[k].lighting)) + "_" + render::termsName(shadings[k].terms), [&](size_t i) {
            const float* c = &images[k].rgba[i * 4];
            return glm::dvec3(c[0], c[1], c[2]);
        });
    return ok;
}

// ---- the peers' shading (--peers, picture_peers.h) ----

struct PeerPicture {
    std::string shading;  // peer_METHOD, or exact_v (the ray cast's V)
    render::Terms terms;
    std::vector<glm::dvec3> colour;
};

// The baseline's picture composed from its parts with its own V (the AOV's) against the picture it
// rendered: what the composition itself adds to every peer's row (float rounding only, if it is the
// baseline's shading).
void printCompositionCheck(const picture::BaselineParts& parts, const render::RenderedImage& baseline) {
    const size_t pixels = size_t(parts.width) * parts.height;
    std::vector<float> ownV(pixels);
    for (size_t i = 0; i < pixels; ++i) ownV[i] = baseline.aov.visibility[i * 4];
    const std::vector<glm::dvec3> composed = picture::composeWithV(parts, ownV, true);
    double maxAbs = 0.0, absolute = 0.0, total = 0.0;
    size_t covered = 0;
    for (size_t i = 0; i < pixels; ++i) {
        if (!(baseline.aov.position[i * 4 + 3] > 0.5f)) continue;
        const glm::dvec3 rendered(baseline.rgba[i * 4], baseline.rgba[i * 4 + 1], baseline.rgba[i * 4 + 2]);
        const glm::dvec3 d = glm::abs(composed[i] - rendered);
        maxAbs = std::max({maxAbs, d.x, d.y, d.z});
        absolute += std::abs(luminance(composed[i]) - luminance(rendered));
        total += luminance(rendered);
        ++covered;
    }
    std::printf("picture_peer_check composed=baseline_v pixels=%zu max_abs=%.6f rel_mae=%.6f\n", covered, maxAbs, ratio(absolute, total));
}

// How far a V moves the baseline's own picture, per class: sum |Y - Y_baseline| / sum Y_baseline
// (for shadow_map_pcf: the two depth maps' difference, the baseline's fitted to every caster at its
// own size and bias, the peer's to the foliage with the shared wood map).
void printShift(const std::string& shading, const std::vector<glm::dvec3>& colour, const render::RenderedImage& baseline,
                const std::vector<uint32_t>& classes) {
    for (int c = 0; c < kClassCount; ++c) {
        const Sums s = compare(
            classes, c, [&](size_t i) { return luminance(colour[i]); },
            [&](size_t i) { return luminance(glm::dvec3(baseline.rgba[i * 4], baseline.rgba[i * 4 + 1], baseline.rgba[i * 4 + 2])); });
        std::printf("picture_peer_shift shading=%s class=%s pixels=%zu rel_diff_to_baseline=%.4f\n", shading.c_str(), kClassNames[c], s.pixels,
                    ratio(s.absolute, s.reference));
    }
}

// --peers: each method's V in the baseline's shading, against the reference (complete; with --splits
// the sun alone too: the sky alone is the baseline's ambient row, the same for every V), then the
// exact V's. `baseline`: the baseline's complete frame, with its AOVs.
bool runPeers(host::VulkanHost& host, const Options& o, const scene::Scene& tree, const render::RenderSettings& settings,
              const render::RenderedImage& baseline, const std::vector<uint32_t>& classes, const ReferenceImages& ref,
              std::vector<PeerPicture>* pictures, std::string* error) {
    if (baseline.aov.lightCount != 1)
        return (*error = "--peers: the peers' shading takes one sun, the frame has " + std::to_string(baseline.aov.lightCount) + " lights"),
               false;
    render::RenderedImage ambient, albedo;
    render::Camera unusedCamera;
    double unusedMs = 0.0;
    if (!renderShading(host, tree, settings, {render::Lighting::Baseline, render::Terms::Ambient}, &ambient, &unusedCamera, &unusedMs, error) ||
        !renderShading(host, tree, settings, {render::Lighting::Baseline, render::Terms::None}, &albedo, &unusedCamera, &unusedMs, error))
        return false;
    const picture::BaselineParts parts =
        picture::baselineParts(ambient, albedo, baseline.aov, glm::dvec3(settings.lightDirection), glm::dvec3(settings.lightColor));
    printCompositionCheck(parts, baseline);
    picture::PeerRun run;
    const uint32_t mapSize = o.peerMapSize > 0 ? o.peerMapSize : settings.shadowMapSize;
    const render::LeafModel leaf = o.peerLeaf.empty() ? settings.leafModel : o.peerLeaf == "paper" ? render::LeafModel::Paper : render::LeafModel::Physical;
    if (!picture::peerVisibilities(host, tree, baseline.aov, glm::dvec3(settings.lightDirection), mapSize, o.peers,
                                   leaf == render::LeafModel::Paper, kTimedFrames, &run, error))
        return (*error = "--peers: " + *error), false;
    std::printf("picture_peers map=%u points=%zu occluder_map_ms=%.3f leaf=%s\n", run.mapSize, run.points, run.occluderMapMs,
                render::leafModelName(leaf));
    for (const picture::PixelVisibility& row : run.rows) {
        const std::string shading = row.name == "exact" ? "exact_v" : "peer_" + row.name;
        if (row.name != "exact")
            std::printf("picture_peer_frame shading=%s light_pass_ms=%.3f lookup_ms=%.3f frame_ms=%.3f\n", shading.c_str(), row.lightPassMs,
                        row.lookupMs, row.lightPassMs + row.lookupMs);
        std::vector<render::Terms> terms = {render::Terms::Complete};
        if (o.splits) terms.push_back(render::Terms::Direct);
        for (render::Terms t : terms) {
            PeerPicture p{shading, t, picture::composeWithV(parts, row.v, t == render::Terms::Complete)};
            printErrorRows(shading, t, [&](size_t i) { return p.colour[i]; }, classes, ref);
            if (t == render::Terms::Complete) printShift(shading, p.colour, baseline, classes);
            pictures->push_back(std::move(p));
        }
    }
    return true;
}

bool writePeerPictures(const std::string& dir, const std::vector<PeerPicture>& pictures, uint32_t width, uint32_t height, std::string* error) {
    for (const PeerPicture& p : pictures)
        if (!writeRgbExr(dir, p.shading + "_" + render::termsName(p.terms), width, height, [&](size_t i) { return p.colour[i]; }, error))
            return false;
    return true;
}

// FLIP on the pictures in `folder`: the script's lines, relayed to stdout.
bool runFlip(const std::filesystem::path& folder, std::string* error) {
    std::fflush(stdout);
    const std::string command = "'" + flipPython() + "' '" + CANOPY_FLIP_SCRIPT + "' '" + folder.string() + "'";
    if (folder.string().find('\'') != std::string::npos) return (*error = folder.string() + ": a quote in the FLIP folder's name"), false;
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return (*error = "cannot run " + command), false;
    char line[512];
    while (std::fgets(line, sizeof line, pipe)) std::fputs(line, stdout);
    const int status = pclose(pipe);
    if (status != 0) return (*error = "FLIP (" + command + ") failed with status " + std::to_string(status)), false;
    return true;
}

bool run(host::VulkanHost& host, const Options& o, std::string* error) {
    scene::Scene tree;
    if (!makeScene(o, &tree, error)) return false;
    // Canopy's picture has its render-time bake (Eq. 3), as `canopy render` makes it.
    scene::Scene baked = tree;
    render::SceneBakeSettings bake;
    bake.resolution = o.bakeResolution;
    render::RenderSettings settings = o.shading;
    settings.width = o.width;
    settings.height = o.height;
    bake.ambientColor = glm::dvec3(settings.ambientColor);
    bake.leafBounce = render::bakesLeafBounce(settings);
    bake.leafNeighbourRays = render::bakesLeafNeighbourRays(settings);
    if (!render::bakeSceneInPlace(host, baked, bake, nullptr, error)) return (*error = "render-time bake: " + *error), false;

    std::vector<Shading> shadings = {{render::Lighting::Canopy, render::Terms::Complete}, {render::Lighting::Baseline, render::Terms::Complete}};
    if (o.splits)
        for (render::Terms t : {render::Terms::Ambient, render::Terms::Direct})
            for (render::Lighting l : {render::Lighting::Canopy, render::Lighting::Baseline}) shadings.push_back({l, t});
    std::vector<render::RenderedImage> images(shadings.size());
    std::vector<double> gpuMs(shadings.size());
    render::Camera camera;
    for (size_t k = 0; k < shadings.size(); ++k)
        if (!renderShading(host, shadings[k].lighting == render::Lighting::Canopy ? baked : tree, settings, shadings[k], &images[k],
                           &camera, &gpuMs[k], error))
            return false;

    const test::PathScene scene = test::pathSceneOf(tree, o.shadingNormals);
    reference::PathCamera pathCamera;
    pathCamera.position = glm::dvec3(camera.position);
    pathCamera.target = glm::dvec3(camera.target);
    pathCamera.up = glm::dvec3(camera.up);
    pathCamera.fovYDegrees = camera.fovYDegrees;
    pathCamera.width = o.width;
    pathCamera.height = o.height;
    const std::vector<uint32_t> classes =
        classify(images[0].aov, scene, pathCamera, glm::dvec3(settings.lightDirection), o.matchDistance);
    const ReferenceImages ref = renderReference(scene, pathCamera, settings, o);
    size_t matched = 0, covered = 0;
    for (size_t i = 0; i < classes.size(); ++i) {
        matched += classes[i] != kUnmatched;
        covered += images[0].aov.position[i * 4 + 3] > 0.5f;
    }
    std::printf("picture scene=%s leaves=%zu image=%ux%u spp=%u depth=%u matched=%zu pixels=%zu reference_s=%.1f textured=%zu coloured=%zu\n",
                o.scene.c_str(), tree.leaves.size(), o.width, o.height, o.spp,
                o.depth, matched, covered, ref.seconds, scene.texturedTriangles, scene.colouredTriangles);
    std::printf("picture_lobes normal=%s\n", o.shadingNormals ? "shading" : "plane");
    for (size_t k = 0; k < shadings.size(); ++k)
        std::printf("picture_frame shading=%s terms=%s gpu_ms=%.3f\n", render::lightingName(shadings[k].lighting),
                    render::termsName(shadings[k].terms), gpuMs[k]);
    printReferenceFigures(classes, ref);
    for (size_t k = 0; k < shadings.size(); ++k) printErrors(shadings[k], images[k], classes, ref);
    if (o.splits) {
        render::RenderedImage firstScatter;
        render::Camera unusedCamera;
        double unusedMs = 0.0;
        if (!renderShading(host, baked, settings, {render::Lighting::Canopy, render::Terms::Direct, true}, &firstScatter, &unusedCamera,
                           &unusedMs, error))
            return false;
        printBudget(images, firstScatter, classes, ref);
    }
    std::vector<PeerPicture> peerPictures;
    if (!o.peers.empty() && !runPeers(host, o, tree, settings, images[1], classes, ref, &peerPictures, error)) return false;
    if (!o.exrPath.empty() && !writePictures(o.exrPath, images, ref, classes, o.width, o.height, error)) return false;
    if (o.flipDir.empty() && !o.flip) return true;
    // Without --flip-dir the pictures go to a folder of this process's own, removed afterwards.
    const std::filesystem::path folder =
        o.flipDir.empty() ? std::filesystem::temp_directory_path() / ("canopy_picture_flip_" + std::to_string(getpid())) : std::filesystem::path(o.flipDir);
    std::error_code ec;
    if (o.flipDir.empty() && !std::filesystem::create_directory(folder, ec))
        return (*error = folder.string() + ": cannot make the FLIP folder: " + ec.message()), false;
    bool ok = writeFlipPictures(folder.string(), shadings, images, ref, classes, o.width, o.height, error) &&
              writePeerPictures(folder.string(), peerPictures, o.width, o.height, error) && (!o.flip || runFlip(folder, error));
    if (o.flipDir.empty()) std::filesystem::remove_all(folder, ec);
    return ok;
}

}  // namespace

int main(int argc, char** argv) {
    Options parsed;
    if (const int status = parseArgs(argc, argv, &parsed)) return status < 0 ? 0 : status;
    return bench::runTool<Options>(
        "canopy_picture", argc, argv, [&](int, char**, Options* o) { return *o = parsed, true; }, run);
}
