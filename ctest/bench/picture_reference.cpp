// canopy_picture: the picture a user sees against the light that really arrives (issue 23 item 2,
// docs/picture.md). The default scene (the embedded procedural tree and its ground, `canopy
// render`'s defaults) is rendered by the sample renderer with Canopy and with the baseline, and by
// the reference path tracer (ctest/reference/path_tracer.h: thin leaves with diffuse R = C and
// T = t C, t the leaf transparency, full multiple scattering, the sun and the uniform sky of the
// renderer's light colour and ambient) through the same pixel centres.
//
//   canopy_picture [--width W --height H] [--leaves N --seed S] [--spp N] [--threads N] [--depth N]
//                  [--splits] [--bake-resolution N] [--match-distance D] [--exr OUT.exr]
//                  [--leaf-model paper|physical] [--crown-terms LIST]
//
// --leaf-model and --crown-terms (a comma list of scatter, transmission, sky, or none) choose Canopy's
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
//   picture_noise class=C pixels=N reference_noise=X mean_reference=X
//       the reference's own relative error: the relative MAE between its two halves (each spp / 2)
//       over 2, which is what the full reference's error is for independent Gaussian noise;
//   picture_error shading=S terms=T class=C pixels=N rel_mae=X mean_ratio=X
//       relative MAE (sum |Y - Y_ref| / sum Y_ref) and mean luminance over the reference's: for
//       canopy and baseline, complete against sun + sky; with --splits also ambient against the sky
//       pass and direct against the sun pass;
//   picture_single_scatter class=C sun_after_one_event=X
//       the part of the sun's light that reaches the camera after one scattering event (the rest
//       was reflected or transmitted by other surfaces first).
// --exr writes the pictures (linear, top row first) for a look or an image metric: channels
// canopy.{R,G,B} and baseline.{R,G,B} (complete), sun.{R,G,B} and sky.{R,G,B} (the reference's passes,
// their sum the picture) and class (the bits of the classes above, 0 unmatched).
// Deterministic per seed. A measurement tool: the smoke test checks the form of the lines only.
#include <canopy/exr.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_common.h"
#include "path_tracer.h"
#include "scene_bake.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Options {
    uint32_t width = 240, height = 180, leaves = 4000, seed = 1, spp = 64, threads = 2, depth = 12, bakeResolution = 256;
    bool splits = false;
    float matchDistance = 0.02f;
    std::string exrPath;
    render::LeafModel leafModel = render::LeafModel::Physical;
    bool crownScatter = true, crownTransmission = true, skyOcclusion = true;
};

// --crown-terms: which of the physical leaf's scattered-light terms are on.
bool parseCrownTerms(const std::string& list, Options* o) {
    o->crownScatter = o->crownTransmission = o->skyOcclusion = false;
    if (list == "none") return true;
    size_t start = 0;
    while (start <= list.size()) {
        const size_t end = std::min(list.find(',', start), list.size());
        const std::string name = list.substr(start, end - start);
        bool* term = name == "scatter" ? &o->crownScatter : name == "transmission" ? &o->crownTransmission : name == "sky" ? &o->skyOcclusion : nullptr;
        if (!term)
            return std::fprintf(stderr, "canopy_picture: error: --crown-terms %s: '%s' is not scatter, transmission, sky or none\n",
                                list.c_str(), name.c_str()),
                   false;
        *term = true;
        start = end + 1;
    }
    return true;
}

const char* kUsage =
    "usage: canopy_picture [--width W] [--height H] [--leaves N] [--seed S] [--spp N] [--threads N] [--depth N]\n"
    "                      [--splits] [--bake-resolution N] [--match-distance D] [--exr OUT.exr]\n"
    "                      [--leaf-model paper|physical] [--crown-terms scatter,transmission,sky|none]\n";

bool parseBounded(const std::string& text, const std::string& what, uint32_t lo, uint32_t hi, uint32_t* out) {
    if (!bench::parseUint(text, what.c_str(), out)) return false;
    if (*out < lo || *out > hi)
        return std::fprintf(stderr, "canopy_picture: error: %s %s: not in [%u, %u]\n", what.c_str(), text.c_str(), lo, hi), false;
    return true;
}

struct CountOption {
    const char* name;
    uint32_t Options::*field;
    uint32_t lo, hi;
};
const CountOption kCountOptions[] = {
    {"--width", &Options::width, 8, 8192},      {"--height", &Options::height, 8, 8192},
    {"--leaves", &Options::leaves, 1, 2000000}, {"--seed", &Options::seed, 0, 0xFFFFFFFFu},
    {"--spp", &Options::spp, 2, 1000000},       {"--threads", &Options::threads, 1, 64},
    {"--depth", &Options::depth, 1, 100000},    {"--bake-resolution", &Options::bakeResolution, 16, 4096},
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ArgCursor args(argc, argv, kUsage);
    while (args.next()) {
        const std::string a = args.arg();
        if (a == "--splits") {
            o->splits = true;
            continue;
        }
        std::string v;
        bool ok = false;
        const CountOption* count = nullptr;
        for (const CountOption& c : kCountOptions)
            if (a == c.name) count = &c;
        if (count) {
            ok = args.value(&v) && parseBounded(v, a, count->lo, count->hi, &(o->*count->field));
        } else if (a == "--exr") {
            ok = args.value(&o->exrPath);
        } else if (a == "--leaf-model") {
            ok = args.value(&v) && render::leafModelFromName(v, &o->leafModel);
            if (!ok && !v.empty()) std::fprintf(stderr, "canopy_picture: error: --leaf-model %s: not paper or physical\n", v.c_str());
        } else if (a == "--crown-terms") {
            ok = args.value(&v) && parseCrownTerms(v, o);
        } else if (a == "--match-distance") {
            ok = args.value(&v) && bench::parseFloat(v, "--match-distance", 1e-6f, 10.f, &o->matchDistance);
        } else {
            std::fprintf(stderr, "canopy_picture: error: unknown option %s\n%s", a.c_str(), kUsage);
        }
        if (!ok) return false;
    }
    if (o->spp % 2) return std::fprintf(stderr, "canopy_picture: error: --spp %u: must be even (two halves)\n", o->spp), false;
    // Refused before the minutes of rendering, not after them.
    const std::filesystem::path folder = std::filesystem::path(o->exrPath).parent_path();
    if (!o->exrPath.empty() && !folder.empty() && !std::filesystem::is_directory(folder))
        return std::fprintf(stderr, "canopy_picture: error: --exr %s: no folder %s\n", o->exrPath.c_str(), folder.string().c_str()), false;
    return true;
}

double luminance(const glm::dvec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// ---- the reference ----

// The path tracer's scene: every surface of `s` (receivers too), leaves as R = C, T = t C.
struct ReferenceScene {
    std::unique_ptr<reference::LightCasters> geometry;
    std::vector<reference::PathSurface> surfaces;
};

ReferenceScene referenceScene(const scene::Scene& s) {
    ReferenceScene r;
    std::vector<int> materialOf;
    r.geometry = test::castersOf(s, true, &materialOf);
    r.surfaces.resize(materialOf.size());
    for (const reference::Triangle& t : r.geometry->triangles()) {
        const int m = materialOf[t.index];
        const scene::Material material = m >= 0 && size_t(m) < s.materials.size() ? s.materials[size_t(m)] : scene::Material{};
        const glm::dvec3 colour(material.baseColor);
        r.surfaces[t.index].reflectance = colour;
        // A leaf transmits t C diffusely (Leaf::transparency: the material's, the one Eq. 3 assumes).
        if (t.leafId > 0) r.surfaces[t.index].transmittance = double(s.leaves[t.leafId - 1].transparency) * colour;
    }
    return r;
}

// The four passes of the reference (sun and sky, two halves each) and the single-scattering sun.
struct ReferenceImages {
    std::vector<glm::dvec3> sun[2], sky[2], sunOnce;
    double seconds = 0.0;
    glm::dvec3 sunAt(size_t i) const { return 0.5 * (sun[0][i] + sun[1][i]); }
    glm::dvec3 skyAt(size_t i) const { return 0.5 * (sky[0][i] + sky[1][i]); }
};

ReferenceImages renderReference(const ReferenceScene& scene, const reference::PathCamera& camera,
                                const render::RenderSettings& settings, const Options& o) {
    reference::PathLights lights;
    lights.sunDirection = glm::dvec3(settings.lightDirection);
    lights.sunIrradiance = kPi * glm::dvec3(settings.lightColor);  // Canopy shades a lit Lambert surface C * colour * cos
    lights.skyRadiance = glm::dvec3(settings.ambientColor);
    reference::PathSettings path;
    path.maxDepth = o.depth;
    const reference::PathTracer tracer(*scene.geometry, scene.surfaces, lights, path);
    reference::PathSettings once = path;
    once.maxDepth = 1;
    const reference::PathTracer single(*scene.geometry, scene.surfaces, lights, once);
    const auto start = std::chrono::steady_clock::now();
    ReferenceImages r;
    const uint32_t half = o.spp / 2;
    for (uint32_t h = 0; h < 2; ++h) {
        r.sun[h] = reference::renderPass(tracer, camera, reference::PathPass::Sun, half, 2ull * o.seed + h, o.threads);
        r.sky[h] = reference::renderPass(tracer, camera, reference::PathPass::Sky, half, 2ull * o.seed + h, o.threads);
    }
    r.sunOnce = reference::renderPass(single, camera, reference::PathPass::Sun, half, 2ull * o.seed + 7, o.threads);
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
std::vector<uint32_t> classify(const render::AovImages& aov, const ReferenceScene& scene, const reference::PathCamera& camera,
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
};

// The renderer's frame for `shading`: its colour and AOVs.
bool renderShading(host::VulkanHost& host, const scene::Scene& scene, render::RenderSettings settings, const Shading& shading,
                   render::RenderedImage* image, render::Camera* camera, std::string* error) {
    settings.lighting = shading.lighting;
    settings.terms = shading.terms;
    settings.aovs = true;
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(host, scene, settings, error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, error) || !renderer->renderFrame(frame, image, nullptr, error)) return false;
    *camera = frame.camera;
    if (image->nonFiniteValues > 0) return (*error = std::to_string(image->nonFiniteValues) + " non-finite values in the frame"), false;
    return true;
}

void printErrors(const Shading& shading, const render::RenderedImage& image, const std::vector<uint32_t>& classes,
                 const ReferenceImages& ref) {
    auto rendered = [&](size_t i) { return luminance(glm::dvec3(image.rgba[i * 4], image.rgba[i * 4 + 1], image.rgba[i * 4 + 2])); };
    auto truth = [&](size_t i) {
        const glm::dvec3 sun = ref.sunAt(i), sky = ref.skyAt(i);
        return luminance(shading.terms == render::Terms::Ambient ? sky : shading.terms == render::Terms::Direct ? sun : sun + sky);
    };
    for (int c = 0; c < kClassCount; ++c) {
        const Sums s = compare(classes, c, rendered, truth);
        std::printf("picture_error shading=%s terms=%s class=%s pixels=%zu rel_mae=%.4f mean_ratio=%.4f\n",
                    shading.lighting == render::Lighting::Canopy ? "canopy" : "baseline", render::termsName(shading.terms),
                    kClassNames[c], s.pixels, ratio(s.absolute, s.reference), ratio(s.rendered, s.reference));
    }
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

bool run(host::VulkanHost& host, const Options& o, std::string* error) {
    scene::ProceduralTreeParams params;
    params.leafCount = o.leaves;
    params.seed = o.seed;
    const scene::Scene tree = scene::makeProceduralTree(params);
    // Canopy's picture has its render-time bake (Eq. 3), as `canopy render` makes it.
    scene::Scene baked = tree;
    render::SceneBakeSettings bake;
    bake.resolution = o.bakeResolution;
    render::RenderSettings settings;
    settings.width = o.width;
    settings.height = o.height;
    settings.leafModel = o.leafModel;
    settings.crownScatter = o.crownScatter;
    settings.crownTransmission = o.crownTransmission;
    settings.skyOcclusion = o.skyOcclusion;
    bake.ambientColor = glm::dvec3(settings.ambientColor);
    if (!render::bakeSceneInPlace(host, baked, bake, nullptr, error)) return (*error = "render-time bake: " + *error), false;

    std::vector<Shading> shadings = {{render::Lighting::Canopy, render::Terms::Complete}, {render::Lighting::Baseline, render::Terms::Complete}};
    if (o.splits)
        for (render::Terms t : {render::Terms::Ambient, render::Terms::Direct})
            for (render::Lighting l : {render::Lighting::Canopy, render::Lighting::Baseline}) shadings.push_back({l, t});
    std::vector<render::RenderedImage> images(shadings.size());
    render::Camera camera;
    for (size_t k = 0; k < shadings.size(); ++k)
        if (!renderShading(host, shadings[k].lighting == render::Lighting::Canopy ? baked : tree, settings, shadings[k], &images[k],
                           &camera, error))
            return false;

    const ReferenceScene scene = referenceScene(tree);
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
    std::printf("picture scene=%s leaves=%zu image=%ux%u spp=%u depth=%u matched=%zu pixels=%zu reference_s=%.1f\n",
                tree.source.c_str(), tree.leaves.size(), o.width, o.height, o.spp, o.depth, matched, covered, ref.seconds);
    printReferenceFigures(classes, ref);
    for (size_t k = 0; k < shadings.size(); ++k) printErrors(shadings[k], images[k], classes, ref);
    return o.exrPath.empty() || writePictures(o.exrPath, images, ref, classes, o.width, o.height, error);
}

}  // namespace

int main(int argc, char** argv) {
    return bench::runTool<Options>("canopy_picture", argc, argv, parseArgs, run);
}
