#include "scene_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <exception>
#include <utility>

#include "crown_bounce.h"
#include "impostor_stage.h"
#include "light_stage.h"
#include "lod_stage.h"
#include "main_pass.h"
#include "pipelines.h"
#include "scene_resources.h"
#include "wind_stream.h"

namespace canopy::render {

namespace {

bool checkLight(const glm::vec3& direction, std::string* error) {
    if (!isFinite(direction) || glm::length(direction) < 1e-6f) {
        *error = "the light direction must be a finite, non-zero vector";
        return false;
    }
    return true;
}

std::string number(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    return text;
}

bool checkSettings(const RenderSettings& s, std::string* error) {
    if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384) {
        *error = "image size " + std::to_string(s.width) + "x" + std::to_string(s.height) + " is out of range (1..16384)";
        return false;
    }
    if (s.shadowMapSize < 16 || s.shadowMapSize > 8192) {
        *error = "shadow map size " + std::to_string(s.shadowMapSize) + " is out of range (16..8192)";
        return false;
    }
    if (s.lights.size() > kMaxSceneLights) {
        *error = std::to_string(s.lights.size()) + " lights: a frame shades at most " + std::to_string(kMaxSceneLights);
        return false;
    }
    for (size_t k = 0; k < s.lights.size(); ++k)
        if (!checkSceneLight(s.lights[k], "light " + std::to_string(k), error)) return false;
    const std::vector<SceneLight> lights = createdLights(s);
    if (s.lighting == Lighting::Baseline && (lights.size() != 1 || lights.front().kind != LightType::Directional)) {
        *error = "baseline lighting (one depth shadow map) renders one directional light; spot, point and several lights "
                 "need --lighting canopy";
        return false;
    }
    if (s.temporalV && (!(s.temporalAlpha > 0.f && s.temporalAlpha <= 1.f) || !(s.temporalRejectPixels >= 0.f) ||
                        !std::isfinite(s.temporalRejectPixels))) {
        *error = "temporal V: the blend weight " + number(s.temporalAlpha) + " must be in (0, 1] and the rejection tolerance " +
                 number(s.temporalRejectPixels) + " pixels finite and >= 0";
        return false;
    }
    if (!impostorSettingsError(s).empty()) {
        *error = impostorSettingsError(s);
        return false;
    }
    if (s.lod && !scene::lodSettingsError(s.lodSettings).empty()) {
        *error = "level of detail: " + scene::lodSettingsError(s.lodSettings);
        return false;
    }
    return true;
}


// FeatureReport::lod: the settings, and the leaves the last frame's shading drew of the LOD assets.
std::vector<std::pair<std::string, std::string>> lodJson(const RenderSettings& s, const LodStage* lod) {
    const scene::LodSettings& l = s.lodSettings;
    std::vector<std::pair<std::string, std::string>> out = {
        {"enabled", s.lod ? "true" : "false"},
        {"full_detail_pixels", number(l.fullDetailPixels)},
        {"lowest_detail_pixels", number(l.lowestDetailPixels)},
        {"levels_per_octave", std::to_string(l.levelsPerOctave)},
        {"light_level", s.lodLightFullDetail ? "\"full detail\"" : "\"the shading level\""},
        {"assets", std::to_string(lod ? lod->scene().assets.size() : 0)}};
    if (lod) {
        out.push_back({"full_detail_leaves", std::to_string(lod->fullDetailLeaves())});
        out.push_back({"shading_leaves", std::to_string(lod->shadingLeaves())});
    }
    return out;
}

// Texels of the light map's coarsest layer around a point that shading may read (the 4x4 smooth
// filter's reach and the texel a point rounds to, with one to spare): the far caster culling's margin.
constexpr float kFarCasterMarginTexels = 4.f;

// The far caster culling of this frame (FarCasterView), or false when it cannot be had: off in the
// settings, no cascades (a single map is fitted to its casters: culling would move its texels), or no
// light pass recorded yet (its layers' texel sizes, which depend only on the camera's projection, are
// last frame's, returned in `layers`).
bool farCasterView(const RenderSettings& s, const LightStage& lights, const ViewFrustum& frustum, const glm::vec3& lightDirection,
                   const Bounds& scene, FarCasterView* out, LightCascadesInfo* layers) {
    if (!s.impostorLightCull || !lights.lightPass(0) || lights.cascadeCount() < 2) return false;
    *layers = lightCascadesInfo(lights.lightPass(0));
    float texel = 0.f;
    for (uint32_t c = 0; c < layers->cascadeCount && c < kMaxLightLayers; ++c) texel = std::max(texel, layers->cascades[c].texelSize);
    if (!(texel > 0.f) || !std::isfinite(texel)) return false;
    out->frustum = frustum;
    out->lightDirection = glm::normalize(lightDirection);
    out->lowestY = scene.lo.y, out->highestY = scene.hi.y;
    out->margin = kFarCasterMarginTexels * texel;
    return true;
}

void releaseInstanceTransforms(scene::Scene* scene) {
    for (scene::InstanceSet& set : scene->instanceSets) std::vector<glm::mat4>().swap(set.transforms);
}

// A copy of `scene` holding its instance transforms, which leave `scene` (moved, not copied).
scene::Scene copyMovingTransforms(scene::Scene* scene) {
    std::vector<std::vector<glm::mat4>> transforms;
    for (scene::InstanceSet& set : scene->instanceSets) transforms.push_back(std::move(set.transforms));
    scene::Scene copy = *scene;
    for (size_t s = 0; s < transforms.size(); ++s) copy.instanceSets[s].transforms = std::move(transforms[s]);
    return copy;
}

}  // namespace

const char* lightingName(Lighting l) { return l == Lighting::Baseline ? "baseline" : "canopy"; }
const char* termsName(Terms t) {
    switch (t) {
        case Terms::None: return "none";
        case Terms::Ambient: return "ambient";
        case Terms::Direct: return "direct";
        default: return "complete";
    }
}
namespace {
constexpr std::pair<LightMapEncoding, const char*> kEncodingNames[] = {
    {LightMapEncoding::Rgba32f, "rgba32f"}, {LightMapEncoding::Rgba16f, "rgba16f"}, {LightMapEncoding::Rgba16Unorm, "unorm16"},
    {LightMapEncoding::Rg32fStencil, "stencil"}, {LightMapEncoding::Rg16UnormStencil, "stencil16"}};
}  // namespace

const char* lightMapEncodingName(LightMapEncoding e) {
    for (const auto& [encoding, name] : kEncodingNames)
        if (encoding == e) return name;
    return "unknown";
}
bool lightMapEncodingFromName(const std::string& text, LightMapEncoding* out) {
    for (const auto& [encoding, name] : kEncodingNames)
        if (text == name) return (*out = encoding), true;
    return false;
}
const char* modelName(Model m) { return m == Model::Paper ? "paper" : m == Model::Stepped ? "stepped" : "transmittance"; }

const char* leafModelName(LeafModel m) { return m == LeafModel::Paper ? "paper" : "physical"; }

bool bakesLeafBounce(const RenderSettings& s) { return s.leafModel == LeafModel::Physical && s.leafBounce; }
uint32_t bakesLeafNeighbourRays(const RenderSettings& s) { return bakesLeafBounce(s) && s.leafNeighbours ? kLeafNeighbourRays : 0u; }

bool leafModelFromName(const std::string& name, LeafModel* out) {
    if (name != "paper" && name != "physical") return false;
    *out = name == "paper" ? LeafModel::Paper : LeafModel::Physical;
    return true;
}

bool frameLights(const std::vector<SceneLight>& created, const FrameParams& frame, std::vector<SceneLight>* out,
                 std::string* error) {
    if (frame.lights.empty()) {
        *out = created;
        if (!out->empty() && out->front().kind == LightType::Directional) {
            out->front().direction = frame.lightDirection;
            out->front().color = frame.lightColor;
        }
    } else {
        *out = frame.lights;
    }
    if (out->size() != created.size()) {
        *error = "the frame has " + std::to_string(out->size()) + " light(s); the renderer was made for " +
                 std::to_string(created.size()) + " (each light has its own light pass and map)";
        return false;
    }
    for (size_t k = 0; k < out->size(); ++k) {
        if ((*out)[k].kind != created[k].kind) {
            *error = "light " + std::to_string(k) + " is " + lightTypeName((*out)[k].kind) + " in the frame but was made " +
                     lightTypeName(created[k].kind);
            return false;
        }
        if (!checkSceneLight((*out)[k], "light " + std::to_string(k), error)) return false;
    }
    return true;
}

std::unique_ptr<SceneRenderer> SceneRenderer::create(host::VulkanHost& host, const scene::Scene& scene,
                                                     const RenderSettings& settings, std::string* error) {
    return createFrom(host, scene, nullptr, settings, error);
}

std::unique_ptr<SceneRenderer> SceneRenderer::createReleasingTransforms(host::VulkanHost& host, scene::Scene* scene,
                                                                        const RenderSettings& settings, std::string* error) {
    std::unique_ptr<SceneRenderer> renderer = createFrom(host, *scene, scene, settings, error);
    releaseInstanceTransforms(scene);  // already empty unless creation stopped before the records
    return renderer;
}

std::unique_ptr<SceneRenderer> SceneRenderer::createFrom(host::VulkanHost& host, const scene::Scene& scene, scene::Scene* releasable,
                                                         const RenderSettings& settings, std::string* error) {
    if (!checkSettings(settings, error) || (settings.lights.empty() && !checkLight(settings.lightDirection, error))) return nullptr;
    std::unique_ptr<SceneRenderer> renderer(new SceneRenderer(host, settings));
    // Level of detail draws a copy whose tree assets' foliage triangles follow the leaf order. A
    // releasable scene's transforms move into the copy instead of being copied (and go with its own).
    std::optional<scene::Scene> ordered;
    SceneLod lod;
    if (settings.lod) {
        ordered = releasable ? copyMovingTransforms(releasable) : scene;
        lod = orderSceneForLod(*ordered);
    }
    const scene::Scene& drawn = ordered ? *ordered : scene;
    scene::Scene* drawnReleasable = releasable && ordered ? &*ordered : releasable;
    if (!packScene(drawn, settings.lighting == Lighting::Canopy, settings.leafModel, &renderer->packed_, error)) return nullptr;
    try {
        renderer->build(drawn, settings.lod ? &lod : nullptr, drawnReleasable);
    } catch (const std::exception& e) {
        vkDeviceWaitIdle(host.device());
        *error = std::string("rendering failed: ") + e.what();
        return nullptr;
    }
    return renderer;
}

void SceneRenderer::build(const scene::Scene& scene, SceneLod* lod, scene::Scene* releasable) {
    plan_ = planFrame(scene, packed_, settings_);
    if (lod) {
        plan_.lod = !lod->assets.empty();
        plan_.lodAssets = uint32_t(lod->assets.size());
        plan_.lodSetsAtFullDetail = lod->setsAtFullDetail;
    }
    if (lod && plan_.lod)
        for (const SceneLod::Asset& a : lod->assets)
            for (const glm::mat4& m : scene.instanceSets[a.set].transforms) {
                const float scale = std::max({glm::length(glm::vec3(m[0])), glm::length(glm::vec3(m[1])), glm::length(glm::vec3(m[2]))});
                lodLeafExtent_ = std::max(lodLeafExtent_, a.lod.leafSize * scale);
                lodCrownExtent_ = std::max(lodCrownExtent_, a.lod.crownRadius * scale);
            }
    defaultCamera_ = render::defaultCamera(scene, float(settings_.width) / float(settings_.height), settings_.fovYDegrees);
    layouts_ = std::make_unique<SceneLayouts>(host_);
    resources_ = std::make_unique<SceneResources>(host_, scene, packed_, plan_, layouts_->textureSet, &created_);
    packed_.instances = resources_->instanceRecords();  // the stages below read the records there
    // The LOD stage reads the records in place, so it is made once they are written.
    if (lod && plan_.lod) lod_ = std::make_unique<LodStage>(std::move(*lod), packed_, settings_.lodSettings);
    // With cascades only, as the far caster culling: a single map is fitted to its casters, and a
    // tile's world-space box is not its trees' transformed boxes, so tiles would move its texels.
    if (lod_ && settings_.impostors && settings_.impostorLightLeaves > 0 && plan_.cascades > 1)
        lod_->tileFarCasters(settings_.farCasterTiles);
    // Nothing below reads the scene's transforms (the records hold them): the light stage, the
    // pipelines and the heap they grow are made without a second copy of the placements.
    if (releasable) releaseInstanceTransforms(releasable);
    lights_ = std::make_unique<LightStage>(host_, scene, packed_, plan_, settings_, settings_.lodLightFullDetail ? nullptr : lod_.get(),
                                           &created_);
    plan_.stencilCounts = lights_->stencilCounts();  // the encoding the light stage made (after any fallback)
    pipelines_ = std::make_unique<ScenePipelines>(host_, *layouts_, plan_, settings_, &created_);
    mainPass_ = std::make_unique<MainPass>(host_, *layouts_, packed_, plan_, settings_, &created_);
    wind_ = std::make_unique<WindStream>(host_, scene, packed_, plan_, &created_);
    mainPass_->bindWindVertices(wind_->binding());
    neighbourSun_ = std::make_unique<NeighbourSunStream>(host_, scene, packed_, plan_, createdLights_, &created_);
    mainPass_->bindNeighbourSun(neighbourSun_->binding());
    if (lod_) mainPass_->createLod(*lod_, &created_);
    if (lod_ && settings_.impostors) {
        impostors_ = std::make_unique<ImpostorStage>(host_, scene, *lod_, packed_, settings_, &created_);
        mainPass_->setImpostors(impostors_.get());
    }
    readback_ = std::make_unique<Readback>(host_);
}

SceneRenderer::SceneRenderer(host::VulkanHost& host, const RenderSettings& settings)
    : host_(host), settings_(settings), createdLights_(createdLights(settings)) {}

SceneRenderer::~SceneRenderer() { vkDeviceWaitIdle(host_.device()); }

bool SceneRenderer::frameFromSettings(FrameParams* frame, std::string* error) const {
    *frame = {};
    const std::vector<SceneLight> lights = createdLights(settings_);
    frame->lightDirection = lights.front().kind == LightType::Directional ? lights.front().direction : settings_.lightDirection;
    frame->lightColor = lights.front().color.value_or(settings_.lightColor);
    frame->captureLightMap = settings_.captureLightMap;
    frame->wind = settings_.windDesc;
    const glm::vec3* position = settings_.cameraPosition ? &*settings_.cameraPosition : nullptr;
    const glm::vec3* target = settings_.cameraTarget ? &*settings_.cameraTarget : nullptr;
    return checkLight(frame->lightDirection, error) && resolveCamera(defaultCamera_, position, target, &frame->camera, error);
}

CascadeView SceneRenderer::cascadeView(const Camera& camera) const {
    CascadeView v;
    v.position = camera.position;
    v.forward = glm::normalize(camera.target - camera.position);
    v.tanHalfFovY = std::tan(glm::radians(camera.fovYDegrees) * 0.5f);
    v.aspect = float(settings_.width) / float(settings_.height);
    float zNear = 0.f, zFar = 0.f;
    cameraDepthRange(camera, packed_.all.lo, packed_.all.hi, &zNear, &zFar);
    v.nearDistance = zNear;
    v.shadowDistance = std::max(settings_.shadowDistance > 0.f ? settings_.shadowDistance : zFar, zNear * 1.01f);
    // A reach outside (near, shadow distance) leaves the splits to the shadow distance.
    const float reach = settings_.innerCascadesReach >= 0.f ? settings_.innerCascadesReach : innerCascadesReach(v.tanHalfFovY);
    v.innerCascadesReach = reach > v.nearDistance && reach < v.shadowDistance ? reach : 0.f;
    return v;
}

float SceneRenderer::innerCascadesReach(float tanHalfFovY) const {
    // Why there: nearer, a leaf covers a pixel or more and which leaf is dark shows, so the light map
    // needs leaf-scale texels; beyond, a pixel averages several leaves (and further on, a tree is a
    // few grown leaves or its impostor, which keeps its own baked V), so the last cascade's coarse
    // texels carry what shows. lodLeafPixels' rule solved for the distance at kInnerReachLeafPixels,
    // from the crown's sphere, so plus its diameter to the farthest leaf: the projection and the
    // assets set it, not the scene's size.
    if (!impostors_ || !(lodLeafExtent_ > 0.f)) return 0.f;
    const float leafAtOnePixel = lodLeafExtent_ * float(settings_.height) / (2.f * tanHalfFovY * kInnerReachLeafPixels);
    return leafAtOnePixel + 2.f * lodCrownExtent_;
}

void SceneRenderer::recordFrame(VkCommandBuffer cmd, const FrameParams& frame, const Camera& camera) {
    const SceneDrawing scene{packed_, *resources_, *layouts_, *pipelines_};
    readback_->beginFrame(cmd, frame.timed);
    readback_->recordTimestamp(cmd, FrameMark::Start);
    lights_->recordLightPasses(cmd);  // first: Canopy leaves the command buffer's bindings undefined
    // The uniforms after the light passes (the spot and point matrices are the fit of this record),
    // before the main pass binds them; host writes before the submission need no barrier.
    mainPass_->prepareFrame(camera, {lights_->frame(), frame.lightColor, wind_->frameBlock(frame.wind)}, *lights_);
    readback_->recordTimestamp(cmd, FrameMark::LightPassDone);
    lights_->recordDepthPass(cmd, scene);
    readback_->recordTimestamp(cmd, FrameMark::DepthPassDone);
    mainPass_->record(cmd, scene);
    readback_->recordTimestamp(cmd, FrameMark::MainPassDone);
    if (frame.readBack) {
        const RenderTarget& color = mainPass_->targets().color;
        readback_->recordCopy(cmd, {color.name, color.image.image, color.image.extent, 16, VK_IMAGE_ASPECT_COLOR_BIT,
                                    MainPass::kColorLayout, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                    VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT});
        for (const RenderTarget& aov : mainPass_->targets().aovs)
            readback_->recordCopy(cmd, {aov.name, aov.image.image, aov.image.extent, 16, VK_IMAGE_ASPECT_COLOR_BIT,
                                        MainPass::kColorLayout, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                        VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT});
    }
    if (frame.captureLightMap && lights_->lightPass()) {
        readback_->recordLightMapCopy(cmd, lights_->firstLayerInfo(), LightStage::lightMapConsumer());
    }
    Readback::recordHostVisibility(cmd);
}

bool SceneRenderer::renderFrame(const FrameParams& frame, RenderedImage* image, FrameTiming* timing, std::string* error) {
    std::string localError;
    if (!error) error = &localError;
    std::vector<SceneLight> lights;
    if (!frameLights(createdLights_, frame, &lights, error)) return false;
    Camera camera;
    if (!resolveCamera(frame.camera, nullptr, nullptr, &camera, error)) return false;
    using Clock = std::chrono::steady_clock;
    const auto nsSince = [](Clock::time_point t) { return double(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t).count()); };
    try {
        const Clock::time_point prepareStart = Clock::now();
        if (lod_) {
            // The fades first: the trees drawn as impostors only cast the far tier's light level.
            if (impostors_)
                impostors_->build(camera, -lights.front().direction, lights.front().color.value_or(frame.lightColor));
            const ViewFrustum frustum =
                viewFrustum(cameraViewProj(camera, float(settings_.width) / float(settings_.height), packed_.all.lo, packed_.all.hi));
            // With the far tier (one directional light, whose pass's layers the draws' details match) and
            // its culling's cascades known: the near trees at the coarsest level in the layers shading
            // does not read for them.
            FarCasterView farCasters;
            LightCascadesInfo layers{};
            const bool cullFar =
                impostors_ && farCasterView(settings_, *lights_, frustum, lights.front().direction, packed_.all, &farCasters, &layers);
            lod_->build(camera, float(settings_.height), impostors_ ? &impostors_->fades() : nullptr, settings_.impostorLightLeaves,
                        cullFar ? &farCasters : nullptr, cullFar ? &layers : nullptr);
            mainPass_->prepareLod(*lod_, frustum, impostors_ ? &impostors_->fades() : nullptr,
                                  impostors_ ? &impostors_->trunkless() : nullptr);
        }
        lights_->setWind(frame.wind);
        lights_->beginFrame(lights, cascadeView(camera));
        // No frame is in flight here (each frame waits for its own): the stream can be rewritten.
        if (neighbourSun_ && !lights.empty() && lights.front().kind == LightType::Directional) neighbourSun_->follow(lights.front().direction);
        const double prepareNs = nsSince(prepareStart);
        double recordNs = 0.0;
        check(host_.submitAndWait([&](VkCommandBuffer cmd) {
                  const Clock::time_point recordStart = Clock::now();
                  recordFrame(cmd, frame, camera);
                  recordNs = nsSince(recordStart);
              }),
              "frame submission");
        ++frames_;
        if (timing && frame.timed) {
            *timing = readback_->readTiming();
            timing->cpuPrepareNs = prepareNs;
            timing->cpuRecordNs = recordNs;
        }
        if (image && frame.readBack) {
            readback_->readColor(mainPass_->targets().extent, image);
            image->aov = {};
            if (!mainPass_->targets().aovs.empty())
                image->nonFiniteValues += readback_->readAovs(mainPass_->targets().extent, lights_->lightCount(), &image->aov);
            image->lightMap = {};
            if (frame.captureLightMap && lights_->lightPass())
                image->lightMap = readback_->decodeLightMap(lights_->firstLayerInfo());
        }
    } catch (const std::exception& e) {
        vkDeviceWaitIdle(host_.device());
        *error = std::string("rendering failed: ") + e.what();
        return false;
    }
    return true;
}

bool SceneRenderer::updateBakedAmbient(const scene::Scene& scene) {
    return resources_->updateBakedAmbient(scene, packed_, plan_.vertexStride);
}

FeatureReport SceneRenderer::featureReport() const {
    FeatureReport report = created_;
    const LightPassOutcome outcome = lights_->outcome(frames_);
    report.features = plan_.features(settings_, outcome);
    report.lightPassRasters = outcome.rasters;
    report.firstLightLayers = outcome.firstLightLayers;
    report.lod = lodJson(settings_, lod_.get());
    return report;
}

SceneCounts SceneRenderer::counts() const {
    SceneCounts c = packed_.counts;
    if (lod_) {
        c.lodFullDetailLeaves = size_t(lod_->fullDetailLeaves());
        c.lodShadingLeaves = size_t(lod_->shadingLeaves());
        c.impostors = impostors_ ? size_t(impostors_->drawnImpostors()) : 0;
        c.farLightCulled = size_t(lod_->farLightCulled());
        c.farLightTiled = size_t(lod_->farLightTiled());
        c.mainPassInstances = mainPass_->drawnInstances();
    }
    if (lights_->lightPass(0)) {
        const LightCascadesInfo info = lightCascadesInfo(lights_->lightPass(0));
        for (uint32_t l = 0; l < info.cascadeCount && l < kMaxLightLayers; ++l) {
            c.lightLayerReach.push_back(info.cascades[l].splitDistance);
            c.lightLayerInstances.push_back(info.cascades[l].instancesDrawn);
        }
    }
    return c;
}

bool renderScene(host::VulkanHost& host, const scene::Scene& scene, const RenderSettings& settings, RenderedImage* out,
                 RenderStats* stats, std::string* error) {
    std::string localError;
    if (!error) error = &localError;
    RenderStats localStats;
    if (!stats) stats = &localStats;
    *stats = {};
    if (!checkSettings(settings, error)) return false;
    std::unique_ptr<SceneRenderer> renderer = SceneRenderer::create(host, scene, settings, error);
    if (!renderer) return false;
    FrameParams frame;
    if (!renderer->frameFromSettings(&frame, error)) return false;
    RenderedImage localImage;
    if (!renderer->renderFrame(frame, out ? out : &localImage, nullptr, error)) return false;
    frame.readBack = frame.captureLightMap = false;
    frame.timed = true;
    for (uint32_t f = 0; f < settings.timedFrames; ++f) {
        FrameTiming timing;
        if (!renderer->renderFrame(frame, nullptr, &timing, error)) return false;
        stats->frameTimings.push_back(timing);
    }
    const SceneCounts& counts = renderer->counts();
    stats->primitives = counts.primitives;
    stats->triangles = counts.triangles;
    stats->foliageTriangles = counts.foliageTriangles;
    stats->leaves = counts.leaves;
    stats->textures = counts.textures;
    stats->camera = frame.camera;
    stats->features = renderer->featureReport();
    return true;
}

}  // namespace canopy::render
