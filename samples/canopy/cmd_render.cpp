// `canopy render [SCENE] -o FILE.png|FILE.exr ...`
#include <canopy/exr.h>
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <nlohmann/json.hpp>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "aov_output.h"
#include "forest_options.h"
#include "image_io.h"
#include "light_options.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "vulkan_host.h"
#include "wind_options.h"

namespace {

struct RenderOptions {
    std::string scenePath;
    std::string output;
    uint32_t width = 640, height = 480;
    std::string cameraPos, cameraTarget, lightDir;
    std::vector<std::string> lights;  // --light, repeatable (light_options.h)
    std::string lighting = "canopy", terms = "complete", model = "stepped", lightLookup = "nearest", leafModel = "physical";
    uint32_t lightMapSize = 1024, shadowMapSize = 2048;
    float shadowDistance = 0.f;  // --shadow-distance M: how far the cascades reach (0: the camera's far plane)
    std::string innerCascadesReach = "auto";  // --inner-cascades-reach auto|off|M (RenderSettings::innerCascadesReach)
    std::string lightMapEncoding;  // empty: the renderer's default (render::kDefaultLightMapEncoding)
    bool noPcf = false;
    uint32_t bakeResolution = 256;
    bool noBake = false;
    bool allowNoFoliage = false;
    bool occluderShadows = false;
    std::string dumpLightMap;
    std::string aovPath;
    std::string featuresJson;
    uint32_t timedFrames = 0;
    bool reuseLightMap = false;
    bool forceAllPaths = false;
    uint32_t leaves = 4000, seed = 1;
    bool noGround = false;
    canopy::runner::ForestOptions forest;
    std::string lod = "off", lodLight = "shading";
    std::string selfMaps = "off";  // --self-maps (RenderSettings::selfShadowMaps)
    uint32_t selfMapBuckets = 128, selfMapSize = 512;
    std::string selfMapBlend = "off";  // --self-map-blend (RenderSettings::selfShadowBlend)
    float impostorPixels = 0.f;  // --impostors PX: the far tier's switch size (0: off)
    uint32_t impostorLightLeaves = canopy::render::RenderSettings{}.impostorLightLeaves;  // --impostor-light-leaves K
    std::string impostorLightCull = "on";  // --impostor-light-cull on|off
    uint32_t farCasterTiles = canopy::render::RenderSettings{}.farCasterTiles;  // --far-caster-tiles N
    float lodFullPixels = 4.f, lodLowestPixels = 0.5f;
    uint32_t lodLevelsPerOctave = 4;
    std::vector<std::string> foliage, occluder, receiver;
    std::string device;
    bool validation = false;
    canopy::runner::WindOptions wind;
    std::string savePosed;
};

int fail(const std::string& message) {
    std::fprintf(stderr, "canopy render: error: %s\n", message.c_str());
    return 1;
}

using namespace canopy;

// --model's value (CLI11 has checked it is one of the three).
render::Model modelFromName(const std::string& name) {
    if (name == "transmittance") return render::Model::Transmittance;
    return name == "stepped" ? render::Model::Stepped : render::Model::Paper;
}

// Every check of the output paths before any work, so bad input never leaves an output file.
bool checkOutputs(const RenderOptions& o, std::string* error) {
    const std::string ext = image::extensionOf(o.output);
    if (ext != ".png" && ext != ".exr") {
        *error = "-o " + o.output + ": the output must end in .png (tonemapped sRGB) or .exr (linear float)";
        return false;
    }
    const std::filesystem::path outputDir = std::filesystem::path(o.output).parent_path();
    if (!outputDir.empty() && !std::filesystem::is_directory(outputDir)) {
        *error = "-o " + o.output + ": directory " + outputDir.string() + " does not exist";
        return false;
    }
    if (!o.aovPath.empty()) {
        const std::filesystem::path aovDir = std::filesystem::path(o.aovPath).parent_path();
        if (image::extensionOf(o.aovPath) != ".exr")
            *error = "--aov " + o.aovPath + ": the AOVs are written as .exr (float channels P.X P.Y P.Z N.X N.Y N.Z class V0 ...)";
        else if (!aovDir.empty() && !std::filesystem::is_directory(aovDir))
            *error = "--aov " + o.aovPath + ": directory " + aovDir.string() + " does not exist";
        else if (std::filesystem::path(o.aovPath).lexically_normal() == std::filesystem::path(o.output).lexically_normal())
            *error = "--aov " + o.aovPath + ": the same file as -o";
        if (!error->empty()) return false;
    }
    if (!canopy::runner::checkPosedPath(o.savePosed, error)) return false;
    if (o.dumpLightMap.empty()) return true;
    if (o.lighting != "canopy")
        *error = "--dump-light-map " + o.dumpLightMap + ": needs --lighting canopy (the baseline has no light map)";
    else if (image::extensionOf(o.dumpLightMap) != ".exr")
        *error = "--dump-light-map " + o.dumpLightMap + ": the light map is written as .exr";
    return error->empty();
}

bool parseVectors(const RenderOptions& o, render::RenderSettings* settings, std::string* error) {
    if (!runner::viewFromOptions({o.lightDir, o.cameraPos, o.cameraTarget}, settings, error)) return false;
    if (!o.lights.empty() && !o.lightDir.empty())
        return (*error = "--light-dir is the shorthand for one --light directional:DIR; give one or the other"), false;
    if (!runner::parseLightOptions(o.lights, &settings->lights, error)) return false;
    if (!settings->lights.empty() && o.lighting != "canopy" &&
        (settings->lights.size() > 1 || settings->lights.front().kind != canopy::LightType::Directional))
        return (*error = "--light: baseline lighting renders one directional light; spot, point and several lights need "
                         "--lighting canopy"),
               false;
    return true;
}

// --lod and its thresholds; a bad value is refused naming its option (never printed as nan/inf).
bool lodSettingsFrom(const RenderOptions& o, render::RenderSettings* settings, std::string* error) {
    settings->lod = o.lod == "on";
    settings->selfShadowMaps = o.selfMaps == "on";
    settings->selfShadowBuckets = o.selfMapBuckets;
    settings->selfShadowMapSize = o.selfMapSize;
    settings->selfShadowBlend = o.selfMapBlend == "on";
    settings->lodLightFullDetail = o.lodLight == "full";
    settings->impostors = !(o.impostorPixels == 0.f);  // a non-number reaches the check below, never "off"
    settings->impostorPixels = o.impostorPixels;
    settings->impostorLightLeaves = o.impostorLightLeaves;
    settings->impostorLightCull = o.impostorLightCull == "on";
    settings->farCasterTiles = o.farCasterTiles;
    if (settings->impostors && !(std::isfinite(o.impostorPixels) && o.impostorPixels > 0.f))
        return (*error = "--impostors must be a finite number of pixels > 0 (0: off)"), false;
    scene::LodSettings& l = settings->lodSettings;
    l.fullDetailPixels = o.lodFullPixels;
    l.lowestDetailPixels = o.lodLowestPixels;
    l.levelsPerOctave = o.lodLevelsPerOctave;
    if (!(std::isfinite(l.fullDetailPixels) && l.fullDetailPixels > 0.f))
        *error = "--lod-full-px must be a finite number of pixels > 0";
    else if (!(std::isfinite(l.lowestDetailPixels) && l.lowestDetailPixels >= 0.f))
        *error = "--lod-lowest-px must be a finite number of pixels >= 0";
    else if (l.lowestDetailPixels > l.fullDetailPixels)
        *error = "--lod-lowest-px " + std::to_string(l.lowestDetailPixels) + " is above --lod-full-px " +
                 std::to_string(l.fullDetailPixels) + ": the thresholds are inverted (leaves drop between full and lowest)";
    else if (!scene::lodSettingsError(l).empty())
        *error = "--lod-levels-per-octave: " + scene::lodSettingsError(l);
    return error->empty();
}

bool settingsFrom(const RenderOptions& o, render::RenderSettings* settings, std::string* error) {
    settings->width = o.width;
    settings->height = o.height;
    if (!parseVectors(o, settings, error)) return false;
    settings->lighting = o.lighting == "canopy" ? render::Lighting::Canopy : render::Lighting::Baseline;
    settings->terms = o.terms == "none"      ? render::Terms::None
                      : o.terms == "ambient" ? render::Terms::Ambient
                      : o.terms == "direct"  ? render::Terms::Direct
                                             : render::Terms::Complete;
    settings->model = modelFromName(o.model);
    render::leafModelFromName(o.leafModel, &settings->leafModel);  // checked by the option's IsMember
    settings->lightLookup = runner::lightLookupFromName(o.lightLookup);
    settings->lightMapSize = o.lightMapSize;
    if (!o.lightMapEncoding.empty()) {
        LightMapEncoding encoding;
        if (!render::lightMapEncodingFromName(o.lightMapEncoding, &encoding))
            return (*error = "--light-map-encoding: '" + o.lightMapEncoding + "' is not rgba32f, rgba16f, unorm16, stencil or stencil16"),
                   false;
        settings->lightMapEncoding = encoding;
    }
    settings->shadowMapSize = o.shadowMapSize;
    if (!(std::isfinite(o.shadowDistance) && o.shadowDistance >= 0.f))
        return (*error = "--shadow-distance must be a finite distance >= 0 (0: the camera's far plane)"), false;
    settings->shadowDistance = o.shadowDistance;
    if (!canopy::runner::innerReachFromText(o.innerCascadesReach, &settings->innerCascadesReach))
        return (*error = "--inner-cascades-reach: '" + o.innerCascadesReach + "' is not auto, off or a finite distance > 0"), false;
    settings->pcf = !o.noPcf;
    settings->occluderShadows = o.occluderShadows;
    settings->captureLightMap = !o.dumpLightMap.empty();
    settings->timedFrames = o.timedFrames;
    settings->reuseLightMap = o.reuseLightMap;
    settings->forceAllPaths = o.forceAllPaths;
    settings->aovs = !o.aovPath.empty();
    settings->wind = o.wind.enabled();
    if (!runner::windFromOptions(o.wind, &settings->windDesc, error)) return false;
    return lodSettingsFrom(o, settings, error);
}

bool loadScene(const RenderOptions& o, scene::Scene* scene, std::string* error) {
    if (!runner::checkForestOptions(o.forest, !o.scenePath.empty(), error)) return false;
    if (o.scenePath.empty()) {
        scene::ProceduralTreeParams params;
        params.leafCount = o.leaves;
        params.seed = o.seed;
        params.ground = !o.noGround;
        *scene = o.forest.trees > 0 ? scene::makeProceduralForest(runner::forestParams(o.forest, params))
                                    : scene::makeProceduralTree(params);
        return true;
    }
    if (!std::filesystem::exists(o.scenePath)) return (*error = o.scenePath + ": no such file"), false;
    gltf::LoadOptions load;
    load.rules.addOverrides(o.foliage, o.occluder, o.receiver);
    load.keepInstances = true;  // node and EXT_mesh_gpu_instancing instances drawn instanced, baked once per asset
    if (gltf::loadScene(o.scenePath, load, scene, error) != Result::Success) {
        if (error->find(o.scenePath) == std::string::npos) *error = o.scenePath + ": " + *error;
        return false;
    }
    for (const std::string& w : scene->warnings) std::fprintf(stderr, "canopy render: warning: %s\n", w.c_str());
    // The sample renderer is diffuse (Lambert, the paper's Eq. 6): say what of the file it reads but does not shade.
    size_t metallicRoughness = 0;
    for (const scene::Material& m : scene->materials) metallicRoughness += m.metallicRoughnessTexture >= 0 || m.metallic > 0.f;
    if (metallicRoughness)
        std::fprintf(stderr, "canopy render: note: diffuse shading only: the metallic-roughness of %zu material(s) is read, not shaded\n",
                     metallicRoughness);
    return true;
}

// A scene without foliage is almost always a classification mistake (the leaves' names match no
// pattern), so the runner refuses it by default. With --allow-no-foliage it renders the scene the
// way an engine would: lit normally, with no Canopy pass, allocation or Context (docs/features.md).
bool acceptFoliage(const RenderOptions& o, const scene::Scene& scene, const std::string& label, std::string* error) {
    std::fputs(scene::formatClassificationTable(scene, "canopy render: ").c_str(), stderr);
    if (scene.hasFoliage()) return true;
    if (!o.allowNoFoliage) {
        *error = label + ": " + scene::noFoliageMessage(scene) + "; or pass --allow-no-foliage to render it without Canopy";
        return false;
    }
    std::fprintf(stderr, "canopy render: %s: the scene has no foliage: rendering it without Canopy\n", label.c_str());
    return true;
}

// The load's freed heap (the file's bytes, the parsed JSON, the loader's temporaries: 8.7 MB free in the
// heap after loading a 100,000-tree glTF forest, 0.4 MB after 2,500) given back to the system before the
// device and the renderer allocate: glibc keeps freed pages below its heap's top resident, and without
// this the load's stayed in the frame's peak, 94.2 against 80.7 B an instance (docs/forest.md, "glTF
// forests", memory). Only the load's: a trim after the renderer is made returns lavapipe's creation
// heap instead, which lowers the frame and so makes the creation the peak.
void returnFreedHeap() {
#ifdef __GLIBC__
    malloc_trim(0);
#endif
}

std::unique_ptr<host::VulkanHost> makeHost(const RenderOptions& o, int* validationErrors, std::string* error) {
    if (!o.device.empty()) setenv("CANOPY_VK_DEVICE", o.device.c_str(), 1);
    host::HostOptions options;
    options.validation = o.validation;
    options.preferCpuDevice = false;  // a real GPU when there is one; --device picks explicitly
    options.onValidationMessage = [validationErrors](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id,
                                                     const char* message) {
        const bool isError = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        if (std::string(message).rfind("loader_", 0) == 0) return;
        *validationErrors += isError;
        std::fprintf(stderr, "canopy render: validation %s [%s] %s\n", isError ? "ERROR" : "warning", id, message);
    };
    auto host = host::VulkanHost::create(options, error);
    if (!host) *error = "no usable Vulkan device: " + *error;
    return host;
}

// Render-time bake: Canopy's ambient (Eq. 3) when the file brought none and the picture shows it.
bool bakeIfNeeded(const RenderOptions& o, host::VulkanHost& host, const render::RenderSettings& settings,
                  scene::Scene* scene, std::string* error) {
    const bool ambientShown = settings.terms == render::Terms::Ambient || settings.terms == render::Terms::Complete;
    if (settings.lighting != render::Lighting::Canopy || !ambientShown || !scene->hasFoliage() || scene->hasBakedAmbient())
        return true;
    if (o.noBake) {
        std::fprintf(stderr, "canopy render: --no-bake: foliage ambient is the constant colour (no Eq. 3 occlusion)\n");
        return true;
    }
    render::SceneBakeSettings bake;
    bake.resolution = o.bakeResolution;
    bake.ambientColor = glm::dvec3(settings.ambientColor);
    bake.leafBounce = render::bakesLeafBounce(settings);
    bake.leafNeighbourRays = render::bakesLeafNeighbourRays(settings);
    render::SceneBakeStats stats;
    if (!render::bakeSceneInPlace(host, *scene, bake, &stats, error)) return (*error = "render-time bake: " + *error), false;
    std::fprintf(stderr, "canopy render: baked ambient of %u leaves (N = %u, GPU raster %.1f ms + count %.1f ms, %.0f ms in all)\n",
                 stats.leaves, stats.faceSize, stats.rasterMs, stats.countMs, stats.wallMs);
    return true;
}

struct Rendered {
    render::RenderedImage image;
    render::FrameParams frame;
    std::vector<render::SceneLight> lights;  // the frame's lights as given (frameLights)
    std::vector<render::FrameTiming> timings;
    render::FeatureReport features;
    render::SceneCounts counts;
};

// The renderer made once; the picture, then --timed-frames more frames of the same view with
// timestamps and no readback (the light pass re-rasterised each frame unless --reuse-light-map).
// Without `keepTransforms` the scene's instance transforms are released as soon as the renderer's
// records hold them: nothing the runner does after that reads them but --save-posed, which poses
// every instance (the AOV files take the materials and the source, the bake came before), so a
// forest's placements are held once, not twice, at creation's peak (docs/forest.md, "glTF forests").
bool renderFrames(host::VulkanHost& host, scene::Scene* scene, bool keepTransforms, const render::RenderSettings& settings,
                  Rendered* out, std::string* error) {
    std::unique_ptr<render::SceneRenderer> renderer =
        keepTransforms ? render::SceneRenderer::create(host, *scene, settings, error)
                       : render::SceneRenderer::createReleasingTransforms(host, scene, settings, error);
    if (!renderer || !renderer->frameFromSettings(&out->frame, error) ||
        !render::frameLights(render::createdLights(settings), out->frame, &out->lights, error) ||
        !renderer->renderFrame(out->frame, &out->image, nullptr, error))
        return false;
    render::FrameParams timed = out->frame;
    timed.readBack = timed.captureLightMap = false;
    timed.timed = true;
    for (uint32_t f = 0; f < settings.timedFrames; ++f) {
        render::FrameTiming timing;
        if (!renderer->renderFrame(timed, nullptr, &timing, error)) return false;
        out->timings.push_back(timing);
    }
    out->features = renderer->featureReport();
    out->counts = renderer->counts();
    return true;
}

// The JSON files beside the images, keys in the order written (ordered_json). Non-finite floats are
// written 0: JSON has no NaN, and a reader must never see one.
using Json = nlohmann::ordered_json;

double finiteOrZero(double v) { return std::isfinite(v) ? v : 0.0; }
Json jsonVector(const glm::vec3& v) { return Json::array({finiteOrZero(v.x), finiteOrZero(v.y), finiteOrZero(v.z)}); }
std::string dumped(const Json& json) { return json.dump(2) + "\n"; }

std::string lightMapJson(const render::LightMapDump& lm) {
    Json worldToLight = Json::array();
    for (float v : lm.worldToLight) worldToLight.push_back(finiteOrZero(v));
    Json json;
    json["encoding"] = "R = Zn (nearest foliage light depth), G = Zf (farthest), B = opacity-weighted leaf count";
    json["world_to_light"] = worldToLight;
    json["world_to_light_layout"] = "column-major; x,y in [-1,1] span the map, z in [0,1]";
    json["size"] = {lm.width, lm.height};
    json["light_direction"] = jsonVector(glm::vec3(lm.lightDirection[0], lm.lightDirection[1], lm.lightDirection[2]));
    return dumped(json);
}

bool writeOutputs(const RenderOptions& o, const Rendered& r, std::string* error) {
    const render::RenderedImage& image = r.image;
    const bool png = image::extensionOf(o.output) == ".png";
    if (!(png ? image::writePng(o.output, image.width, image.height, image.rgba8.data(), error)
              : image::writeExr(o.output, image.width, image.height, image.rgba.data(), error)))
        return false;
    if (!o.featuresJson.empty() && !image::writeTextFile(o.featuresJson, render::featuresJson(r.features), error))
        return false;
    if (o.dumpLightMap.empty()) return true;
    const render::LightMapDump& lm = image.lightMap;
    if (lm.width == 0)
        return (*error = "--dump-light-map " + o.dumpLightMap + ": no light map was made for this scene (see --features-json)"),
               false;
    const std::string jsonPath = std::filesystem::path(o.dumpLightMap).replace_extension(".json").string();
    if (!image::writeExr(o.dumpLightMap, lm.width, lm.height, lm.rgba.data(), error) ||
        !image::writeTextFile(jsonPath, lightMapJson(lm), error))
        return false;
    std::fprintf(stderr, "canopy render: wrote light map %s (%ux%u) and %s\n", o.dumpLightMap.c_str(), lm.width, lm.height,
                 jsonPath.c_str());
    return true;
}

void printSummary(const RenderOptions& o, const host::VulkanHost& host, const render::RenderSettings& settings,
                  const std::string& sceneLabel, const Rendered& r) {
    if (!r.timings.empty()) {
        double light = 0, depth = 0, main = 0, prepare = 0, record = 0;
        for (const render::FrameTiming& t : r.timings)
            light += t.lightPassNs, depth += t.depthPassNs, main += t.mainPassNs, prepare += t.cpuPrepareNs, record += t.cpuRecordNs;
        const double n = double(r.timings.size()) * 1e6;
        std::fprintf(stderr, "canopy render: %zu timed frames, mean GPU ms: light pass %.3f, depth pass %.3f, main %.3f, total %.3f\n",
                     r.timings.size(), light / n, depth / n, main / n, (light + depth + main) / n);
        std::fprintf(stderr, "canopy render: mean CPU ms a timed frame: per-instance lists %.3f, recording %.3f\n", prepare / n,
                     record / n);
    }
    const render::SceneCounts& c = r.counts;
    const bool lod = c.lodFullDetailLeaves > 0;
    const render::Camera& camera = r.frame.camera;
    std::fprintf(stderr, "canopy render: device: %s\n", host.deviceDescription().c_str());
    std::fprintf(stderr, "canopy render: scene: %s (%zu primitives, %zu triangles, %zu foliage triangles, %zu leaves, %zu textures)\n",
                 sceneLabel.c_str(), c.primitives, c.triangles, c.foliageTriangles, c.leaves, c.textures);
    if (c.instanceSets > 0)
        std::fprintf(stderr, "canopy render: instancing: %zu tree asset(s) drawn %zu times (%zu triangles %s), geometry stored once\n",
                     c.instanceSets, c.instances, c.drawnTriangles, lod ? "at full detail" : "drawn");
    if (lod)
        std::fprintf(stderr, "canopy render: level of detail: the shading pass drew %zu of the %zu leaves at full detail (%.1f %%)\n",
                     c.lodShadingLeaves, c.lodFullDetailLeaves, 100.0 * double(c.lodShadingLeaves) / double(c.lodFullDetailLeaves));
    std::string layers;
    for (size_t l = 0; l < c.lightLayerInstances.size(); ++l)
        layers += " " + std::to_string(int(std::lround(c.lightLayerReach[l]))) + " m: " + std::to_string(c.lightLayerInstances[l]) + ";";
    if (!layers.empty()) std::fprintf(stderr, "canopy render: light pass layers (reach: instances drawn):%s\n", layers.c_str());
    if (c.impostors > 0 || c.farLightCulled > 0)
        std::fprintf(stderr, "canopy render: far tier: %zu trees drawn as impostors, %zu left out of the light pass (their light columns miss the view), "
                     "%zu cast through their tiles' draws\n", c.impostors, c.farLightCulled, c.farLightTiled);
    std::fprintf(stderr, "canopy render: lighting: %s, terms %s, model %s; camera (%.3g, %.3g, %.3g) -> (%.3g, %.3g, %.3g)\n",
                 render::lightingName(settings.lighting), render::termsName(settings.terms),
                 render::modelName(settings.model), camera.position.x, camera.position.y, camera.position.z,
                 camera.target.x, camera.target.y, camera.target.z);
    std::fprintf(stderr, "canopy render: wrote %s (%ux%u, %s)\n", o.output.c_str(), r.image.width, r.image.height,
                 image::extensionOf(o.output) == ".png" ? "tonemapped sRGB 8-bit" : "linear float RGBA");
}

// Validate everything, load the scene, make the device, bake if needed, render, write.
int runRender(const RenderOptions& o) {
    std::string error;
    render::RenderSettings settings;
    if (!checkOutputs(o, &error) || !settingsFrom(o, &settings, &error)) return fail(error);
    scene::Scene scene;
    if (!loadScene(o, &scene, &error)) return fail(error);
    const std::string sceneLabel = o.scenePath.empty() ? scene.source : o.scenePath;
    if (!acceptFoliage(o, scene, sceneLabel, &error)) return fail(error);
    returnFreedHeap();
    int validationErrors = 0;
    std::unique_ptr<host::VulkanHost> host = makeHost(o, &validationErrors, &error);
    if (!host) return fail(error);
    if (!bakeIfNeeded(o, *host, settings, &scene, &error)) return fail(sceneLabel + ": " + error);
    Rendered rendered;
    if (!renderFrames(*host, &scene, !o.savePosed.empty(), settings, &rendered, &error)) return fail(sceneLabel + ": " + error);
    if (validationErrors > 0)
        return fail(std::to_string(validationErrors) + " validation error(s) while rendering; no image written");
    if (!writeOutputs(o, rendered, &error)) return fail(error);
    if (!o.aovPath.empty() &&
        !runner::writeAovs(o.aovPath, scene, settings, {rendered.image, rendered.lights, rendered.frame.camera}, "canopy render", &error))
        return fail(error);
    if (!o.savePosed.empty() && !runner::savePosedScene(scene, settings.windDesc, o.savePosed, &error)) return fail(error);
    printSummary(o, *host, settings, sceneLabel, rendered);
    return 0;
}

}  // namespace

void addRenderCommand(CLI::App& app) {
    auto options = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Render a scene offscreen to a PNG (tonemapped: clamp to [0,1] + sRGB "
                                                 "OETF) or an EXR (linear float RGBA)");
    cmd->add_option("scene", options->scenePath,
                    "glTF scene (.gltf/.glb). Omitted: the embedded procedural tree on a ground plane")
        ->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", options->output, "Output image: FILE.png or FILE.exr")->required();
    cmd->add_option("--width", options->width, "Image width in pixels (1..16384)")
        ->check(CLI::Range(1u, 16384u))->capture_default_str();
    cmd->add_option("--height", options->height, "Image height in pixels (1..16384)")
        ->check(CLI::Range(1u, 16384u))->capture_default_str();
    cmd->add_option("--camera-pos", options->cameraPos,
                    "Camera position x,y,z in world units (default: a 3/4 view framing the scene, +Y up)");
    cmd->add_option("--camera-target", options->cameraTarget, "Point the camera looks at, x,y,z (default: scene centre)");
    cmd->add_option("--light-dir", options->lightDir,
                    "Direction the light travels, x,y,z (default -0.45,-1,-0.35: from above, front-left); the shorthand for "
                    "one --light directional:DIR");
    cmd->add_option("--light", options->lights,
                    "A light (repeatable, up to 8, each with its own Canopy light map): directional:DIR[:RGB], "
                    "spot:POS:DIR:HALF_ANGLE_DEGREES[:RGB] (half angle 0..80) or point:POS[:RGB], with DIR, POS, RGB as x,y,z. "
                    "RGB: radiance of a directional light; intensity (irradiance at 1 unit) of a spot or point light, by default "
                    "the sun colour scaled so the irradiance at the foliage's centre is that colour. Spot and point lights "
                    "reach just beyond the scene's bounds");
    cmd->add_option("--lighting", options->lighting,
                    "canopy (default): Canopy's light map + baked ambient; baseline: Lambert + depth shadow map + constant ambient")
        ->check(CLI::IsMember({"baseline", "canopy"}))->capture_default_str();
    cmd->add_option("--terms", options->terms,
                    "Lit terms: none (albedo), ambient (ambient only), direct (direct only), complete (both)")
        ->check(CLI::IsMember({"none", "ambient", "direct", "complete"}))->capture_default_str();
    runner::addLightLookupOption(cmd, &options->lightLookup);
    cmd->add_option("--model", options->model,
                    "Canopy leaf attenuation: stepped (default: whole leaves at Zn and Zf, docs/lighting.md), "
                    "transmittance (the linear-depth variant) or paper (Eq. 4 as written)")
        ->check(CLI::IsMember({"paper", "transmittance", "stepped"}))->capture_default_str();
    cmd->add_option("--leaf-model", options->leafModel,
                    "Canopy's leaf (docs/lighting.md, \"The leaf\"): physical (default: reflectance C, diffuse transmittance "
                    "t C from KHR_materials_diffuse_transmission, only the alpha mask's holes pass light straight, with the "
                    "light the crown scatters) or paper (Eq. 6 and the light map's straight leaf transparency)")
        ->check(CLI::IsMember({"paper", "physical"}))->capture_default_str();
    cmd->add_option("--shadow-distance", options->shadowDistance,
                    "How far the cascades (light map and depth map) reach from the camera, in world units; 0 = the camera's "
                    "far plane (docs/forest.md)")->capture_default_str();
    cmd->add_option("--inner-cascades-reach", options->innerCascadesReach,
                    "Where the cascades before the last end, the last still reaching the shadow distance (docs/lod.md, "
                    "\"The vista\"): auto (default: with --impostors, where every tree's leaf is below a pixel, from "
                    "the projection and the leaves' size, not the forest's; else off), off (every split "
                    "follows the shadow distance) or a distance in world units")->capture_default_str();
    cmd->add_option("--light-map-size", options->lightMapSize, "Canopy light map size N (NxN texels; at most the device's image size)")
        ->check(CLI::Range(kMinLightMapSize, kMaxLightMapSize))->capture_default_str();
    cmd->add_option("--light-map-encoding", options->lightMapEncoding,
                    std::string("Canopy: how the light maps store Zn, Zf and the count (docs/lighting.md, \"Encodings\"): rgba32f, "
                                "rgba16f, unorm16, stencil (RG32F + stencil count) or stencil16 (R16G16_UNORM + stencil count). "
                                "Default ") + render::lightMapEncodingName(render::kDefaultLightMapEncoding) +
                        ", or rgba32f where the device samples no stencil format")
        ->check(CLI::IsMember({"rgba32f", "rgba16f", "unorm16", "stencil", "stencil16"}));
    cmd->add_option("--shadow-map-size", options->shadowMapSize, "Baseline shadow map size N (NxN, 16..8192)")
        ->check(CLI::Range(16u, 8192u))->capture_default_str();
    cmd->add_flag("--no-pcf", options->noPcf, "Baseline: one shadow-map tap instead of 3x3 PCF");
    cmd->add_option("--bake-resolution", options->bakeResolution,
                    "Canopy: N of the render-time ambient bake (six NxN views) when the scene has no baked ambient")
        ->check(CLI::Range(kMinBakeResolution, kMaxBakeResolution))->capture_default_str();
    cmd->add_flag("--allow-no-foliage", options->allowNoFoliage,
                  "Render a scene without foliage (lit normally, no Canopy work) instead of refusing it");
    cmd->add_flag("--no-bake", options->noBake,
                  "Canopy: skip the render-time bake; unbaked foliage gets the constant ambient colour");
    cmd->add_flag("--occluder-shadows", options->occluderShadows,
                  "Canopy: add a depth map of the trunk/branches for their own sharp shadows (default off: receivers get "
                  "the light map's term only, the paper's method, one pass and one tap less)");
    cmd->add_option("--timed-frames", options->timedFrames, "Render N more frames with GPU timestamps and print the mean times")
        ->check(CLI::Range(0u, 1000u));
    cmd->add_flag("--reuse-light-map", options->reuseLightMap,
                  "Static light and foliage: rasterise the light map once and reuse it in the timed frames");
    cmd->add_flag("--force-all-paths", options->forceAllPaths,
                  "Comparison: one pipeline with every surface path and the light pass's count weighting, whatever the scene needs");
    cmd->add_option("--features-json", options->featuresJson,
                    "Write what was enabled/left out for this scene, the memory and the pipelines to FILE (docs/features.md)");
    cmd->add_option("--dump-light-map", options->dumpLightMap,
                    "Canopy: write the decoded light map (R=Zn, G=Zf, B=count) to LM.exr and LM.json beside it");
    cmd->add_option("--aov", options->aovPath,
                    "Write per-pixel AOVs to AOV.exr (float channels P.X P.Y P.Z world position, N.X N.Y N.Z shading normal, "
                    "class 0 nothing/1 foliage/2 occluder/3 receiver, V0, V1, ... the transmittance applied to each light's "
                    "direct light) and AOV.json beside it (the lights, leaf transparencies, model, image size)");
    cmd->add_option("--leaves", options->leaves, "Embedded tree: number of leaves (1..2000000)")
        ->check(CLI::Range(1u, 2000000u))->capture_default_str();
    cmd->add_option("--seed", options->seed, "Embedded tree: random seed")->capture_default_str();
    cmd->add_flag("--no-ground", options->noGround, "Embedded tree or forest: leave out the ground plane");
    canopy::runner::addForestOptions(cmd, &options->forest, "rendered");
    cmd->add_option("--lod", options->lod,
                    "Foliage level of detail for the tree assets drawn instanced (docs/lod.md): on drops each instance's "
                    "leaves with its projected leaf size, in the light pass and in shading; off draws every leaf")
        ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    cmd->add_option("--self-maps", options->selfMaps,
                    "A forest under a sun (docs/forest.md, \"Self-shadow maps\"): each tree's own shadow from its asset's "
                    "self-shadow maps (one per light azimuth bucket), the other trees' from the cascades; off: all from the cascades")
        ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    cmd->add_option("--self-map-buckets", options->selfMapBuckets, "Self-shadow maps: azimuth buckets per asset (1..256)")
        ->check(CLI::Range(1u, 256u))->capture_default_str();
    cmd->add_option("--self-map-size", options->selfMapSize, "Self-shadow maps: each map's width and height (8..8192)")
        ->check(CLI::Range(8u, 8192u))->capture_default_str();
    cmd->add_option("--self-map-blend", options->selfMapBlend,
                    "Self-shadow maps: on blends the two azimuth buckets nearest the light by the angle, off reads the nearest")
        ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    cmd->add_option("--lod-full-px", options->lodFullPixels,
                    "Level of detail: leaves projecting to this many pixels or more keep full detail")->capture_default_str();
    cmd->add_option("--lod-lowest-px", options->lodLowestPixels,
                    "Level of detail: below this projected leaf size the level stops falling (<= --lod-full-px)")
        ->capture_default_str();
    cmd->add_option("--lod-light", options->lodLight,
                    "Level of detail in the light pass: shading (each instance at its shading level) or full (every leaf: "
                    "shading alone drops leaves)")
        ->check(CLI::IsMember({"shading", "full"}))->capture_default_str();
    cmd->add_option("--impostors", options->impostorPixels,
                    "The far tier (docs/lod.md): with --lod on, trees whose crowns project below PX pixels across are drawn as "
                    "their asset's impostor, blended over a band to 1.5 PX; 0 = off")->capture_default_str();
    cmd->add_option("--impostor-light-leaves", options->impostorLightLeaves,
                    "The far tier's density shadow: a tree drawn as its impostor only is in the light map as its first K "
                    "leaves, grown and weighted to carry the crown's count (at most its coarsest LOD level's); 0 = its LOD level")
        ->check(CLI::Range(0u, 1000000u))->capture_default_str();
    cmd->add_option("--impostor-light-cull", options->impostorLightCull,
                    "The far tier: leave a tree drawn as its impostor only out of the light pass where its light column "
                    "misses the view (it shades nothing there), and a tree inside a finer cascade's window at its coarsest "
                    "level in the coarser ones (shading reads the finer one there); with cascades, from the second frame on")
        ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    cmd->add_option("--far-caster-tiles", options->farCasterTiles,
                    "The far tier: the trees of a ground tile of about N trees cast as one light-pass instance when every one "
                    "is drawn as its impostor only (the same leaves as their own instances); 0 = off")
        ->check(CLI::Range(0u, 1000000u))->capture_default_str();
    cmd->add_option("--lod-levels-per-octave", options->lodLevelsPerOctave,
                    "Level of detail: levels per halving of the leaf count (1..64)")->capture_default_str();
    cmd->add_option("--foliage", options->foliage,
                    "glTF: force meshes/materials whose name contains NAME to foliage (repeatable; docs/assets.md)");
    cmd->add_option("--occluder", options->occluder, "glTF: force names containing NAME to occluder (repeatable)");
    cmd->add_option("--receiver", options->receiver, "glTF: force names containing NAME to receiver (repeatable)");
    cmd->add_option("--device", options->device, "Vulkan device: index or name substring (default: first GPU, else CPU)");
    canopy::runner::addWindOptions(cmd, &options->wind);
    cmd->add_option("--save-posed", options->savePosed,
                    "Write the scene as posed by the wind at --time (the light map's geometry) to POSED.glb, for any ray caster");
    cmd->add_flag("--validation", options->validation,
                  "Enable VK_LAYER_KHRONOS_validation; any validation error fails the run");
    cmd->callback([options] { canopy::runner::setExitCode(runRender(*options)); });
}
