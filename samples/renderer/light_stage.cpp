#include "light_stage.h"

#include <canopy/lighting.h>
#include <canopy/scene_wind.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "camera.h"
#include "far_caster_tiles.h"
#include "foliage_assets.h"
#include "lod_stage.h"

namespace canopy::render {

namespace {

constexpr float kDefaultLeafTransparency = 0.3f;  // the receivers' leaf transparency without leaves

// The receivers' representative leaf transparency: the mean over the leaves.
float meanLeafTransparency(const scene::Scene& scene) {
    if (scene.leaves.empty()) return kDefaultLeafTransparency;
    double sum = 0.0;
    for (const scene::Leaf& leaf : scene.leaves) sum += leaf.transparency;
    return float(sum / double(scene.leaves.size()));
}

bool sameWind(const WindDesc& a, const WindDesc& b) {
    return a.time == b.time && a.direction[0] == b.direction[0] && a.direction[1] == b.direction[1] &&
           a.direction[2] == b.direction[2] && a.strength == b.strength && a.gust == b.gust;
}

bool sameView(const CascadeView& a, const CascadeView& b) {
    return a.position == b.position && a.forward == b.forward && a.tanHalfFovY == b.tanHalfFovY && a.aspect == b.aspect &&
           a.nearDistance == b.nearDistance && a.shadowDistance == b.shadowDistance &&
           a.innerCascadesReach == b.innerCascadesReach;
}

}  // namespace

LightStage::LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
                       const RenderSettings& settings, const LodStage* lod, FeatureReport* report)
    : objects_(host), packed_(packed), plan_(plan), shadowMapSize_(settings.shadowMapSize),
      cascades_(plan.cascades), reuseMap_(settings.reuseLightMap), lod_(lod), sunColor_(settings.lightColor),
      encoding_(settings.lightMapEncoding.value_or(kDefaultLightMapEncoding)) {
    Bounds foliage;
    for (const scene::Primitive& p : scene.primitives)
        if (p.surface == scene::SurfaceClass::Foliage)
            for (const glm::vec3& q : p.positions) foliage.add(q);
    foliageCentre_ = foliage.empty() ? 0.5f * (packed.all.lo + packed.all.hi) : 0.5f * (foliage.lo + foliage.hi);
    for (const SceneLight& light : createdLights(settings))
        lights_.push_back(resolveLight(light, sunColor_, packed.all.lo, packed.all.hi, foliageCentre_));
    const float model = float(int(settings.model));  // FrameUniforms::canopy.y (scene_frame.glsl)
    createEmptyLightMap(report);  // every light slot without a map reads it
    if (plan.lightPass) {
        createCanopy(scene, settings, report);
        // The physical leaf passes nothing straight: the receivers' leaves in front weigh 1 each.
        const float alpha = plan.physicalLeaf ? 0.f : meanLeafTransparency(scene);
        canopyParams_ = glm::vec4(1.f, model, alpha, scene.hasBakedAmbient() ? 1.f : 0.f);
        receiverLogOverOpacity_ = canopy::leafLogOverOpacity(alpha);
    } else if (plan.canopyLighting) {
        // Canopy with nothing to shadow (no foliage / no direct term).
        canopyParams_ = glm::vec4(1.f, model, kDefaultLeafTransparency, 0.f);
        receiverLogOverOpacity_ = canopy::leafLogOverOpacity(kDefaultLeafTransparency);
    }
    if (plan.physicalLeaf) {
        const glm::vec4 leaf = sceneLeafLayer(scene);
        crownLayer_ = canopy::leafStackLayer(glm::vec3(leaf), leaf.w * glm::vec3(leaf));
        // Instanced assets (a forest) are no one sphere: each receiver finds the crown along its sun ray.
        crownsAlongSunRay_ = plan.instancedAssets;
        if (plan.skyOcclusion || plan.crownTransmission)
            crownSphere_ = plan.instancedAssets ? instancedCrownOf(scene, packed, &crownLeavesOnRay_) : crownSphereOf(scene, &crownLeavesOnRay_);
        if (plan.crownNeighbours) crownBounce_ = crownBounceOf(scene);
    }
    createShadowMap(settings, report);
    prepareStandIns();
    fillShaderLights();
}

// assets_ (declared after objects_) goes first, with its meshes; then objects_: the pass, the context.
LightStage::~LightStage() = default;

void LightStage::collectMessage(MessageSeverity, const char* message, void* user) {
    auto* text = static_cast<std::string*>(user);
    if (!text->empty()) *text += "; ";
    *text += message;
}

void LightStage::createCanopy(const scene::Scene& scene, const RenderSettings& settings, FeatureReport* report) {
    report->canopyContext = true;
    if (createContext(objects_.host().contextDesc(&LightStage::collectMessage, &messages_), &context_) != Result::Success)
        throw std::runtime_error("canopy::createContext refused the device: " + messages_);
    objects_.add([context = context_] { destroyContext(context); });
    // The wind weights of the whole scene, as main's single tree: the assets are in object space, each
    // tree's root near its own origin (canopy/scene_wind.h).
    const scene::SceneWind wind = plan_.wind ? scene::computeWindWeights(scene) : scene::SceneWind{};
    assets_ = std::make_unique<FoliageAssets>(context_, scene, packed_, settings.forceAllPaths, plan_.wind ? &wind : nullptr,
                                              lod_ != nullptr, plan_.physicalLeaf, report, &messages_);
    selfShadowSlots_ = plan_.selfMaps ? assets_->assignSelfShadowSlots() : 0;
    for (const SceneLight& light : lights_) createPass(light, settings, report);
    if (lod_ && lod_->tiled()) createFarCasterTiles(scene, settings, report);
}

void LightStage::createFarCasterTiles(const scene::Scene& scene, const RenderSettings& settings, FeatureReport* report) {
    farTiles_ = std::make_unique<FarCasterTiles>(context_, scene, *lod_, settings.impostorLightLeaves, settings.forceAllPaths,
                                                 plan_.physicalLeaf, report, &messages_);
    for (const Pass& pass : passes_)
        for (const FoliageMesh* mesh : farTiles_->meshes())
            if (prepareLightPassMesh(pass.pass, mesh) != Result::Success)
                throw std::runtime_error("canopy::prepareLightPassMesh failed for a far casters' tile: " + messages_);
}

// Light 0 keeps the names of the single-light renderer ("canopy.light_pass"); light k > 0 is "canopy.light_pass_k".
void LightStage::createPass(const SceneLight& light, const RenderSettings& settings, FeatureReport* report) {
    const size_t k = passes_.size();
    const std::string name = k == 0 ? std::string("canopy.light_pass") : "canopy.light_pass_" + std::to_string(k);
    InstancedLightPassDesc desc;
    desc.width = desc.height = settings.lightMapSize;
    desc.lightType = light.kind;
    desc.cascadeCount = cascades_;  // spot, point: their layers whatever this says
    // One map over everything (a single tree): fitted to the leaves' outline as the single-tree pass's
    // default (LightPassDesc::fit); with cascades each layer follows the camera whatever this says.
    desc.fit = cascades_ == 1 ? LightMapFit::Foliage : LightMapFit::Bounds;
    desc.maxInstances = std::max(assets_->instanceCount(), 1u);
    desc.framesInFlight = 1;  // VulkanHost::submitAndWait: one frame pending at a time
    desc.encoding = encoding_;
    if (k == 0 && selfShadowSlots_ > 0) {
        desc.selfShadowBuckets = settings.selfShadowBuckets;
        desc.selfShadowAssets = selfShadowSlots_;
        desc.selfShadowMapSize = settings.selfShadowMapSize;
    }
    Pass pass;
    pass.kind = light.kind;
    Result created = createInstancedLightPass(context_, desc, &pass.pass);
    // The default stencil encoding needs a sampled stencil format: without one (Canopy refuses it by
    // name, Unsupported) the renderer falls back to Rgba32f and says so; an encoding asked for is not replaced.
    if (created == Result::Unsupported && k == 0 && !settings.lightMapEncoding && isStencilEncoding(encoding_)) {
        encodingFallback_ = std::string("the default ") + lightMapEncodingName(encoding_) + " was refused (" + messages_ + ")";
        messages_.clear();
        encoding_ = desc.encoding = LightMapEncoding::Rgba32f;
        created = createInstancedLightPass(context_, desc, &pass.pass);
    }
    if (created != Result::Success)
        throw std::runtime_error(std::string("canopy::createInstancedLightPass (") + lightTypeName(light.kind) + ", encoding " +
                                 lightMapEncodingName(encoding_) + ") failed: " + messages_);
    objects_.add([p = pass.pass] { destroyLightPass(p); });
    passes_.push_back(pass);
    MemoryReport memory;
    if (queryInstancedLightPassMemory(context_, desc, &memory) == Result::Success)
        for (uint32_t i = 0; i < memory.count; ++i) {
            std::string entry = memory.entries[i].name;  // "light_pass.light_map" -> "<name>.light_map"
            entry = entry.rfind("light_pass", 0) == 0 ? name + entry.substr(std::string("light_pass").size()) : "canopy." + entry;
            report->resources.push_back({entry, uint64_t(memory.entries[i].bytes)});
        }
    for (const FoliageDraw& d : assets_->draws())
        if (prepareLightPassMesh(pass.pass, d.mesh) != Result::Success)
            throw std::runtime_error("canopy::prepareLightPassMesh failed: " + messages_);
    PipelineUse use{name, {{"use_alpha_mask", assets_->alphaMasks() ? 1 : 0},
                           {"count_weighting", assets_->countWeighting() ? 1 : 0},
                           {"wind", plan_.wind ? 1 : 0}}};
    if (k > 0) use.specConstants.push_back({"light_type", int(desc.lightType)});
    report->pipelines.push_back(use);
    // The map-initialising draw exists only where Canopy chose it (CPU devices, LightMapInit).
    if (lightPassFeatures(pass.pass).initByDraw && !report->hasPipeline("canopy.light_map_init"))
        report->pipelines.push_back({"canopy.light_map_init", {{"init_by_draw", 1}}});
}

void LightStage::createEmptyLightMap(FeatureReport* report) {
    emptyLightMap_ = objects_.image(VK_FORMAT_R32G32B32A32_SFLOAT, {1, 1},
                                    VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT, 1,
                                    /*arrayView*/ true);
    report->resources.push_back({"renderer.empty_light_map", deviceBytes(objects_.device(), emptyLightMap_)});
    // The count slots of the RGBA encodings and past the lights (stencil_counts pipelines read N = 0 there).
    emptyCountMap_ = objects_.image(VK_FORMAT_R8_UINT, {1, 1}, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                    VK_IMAGE_ASPECT_COLOR_BIT, 1, /*arrayView*/ true);
    report->resources.push_back({"renderer.empty_count_map", deviceBytes(objects_.device(), emptyCountMap_)});
    VkSamplerCreateInfo info{.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = info.minFilter = VK_FILTER_NEAREST;
    info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    nearestSampler_ = objects_.sampler(info);
}

void LightStage::createShadowMap(const RenderSettings& settings, FeatureReport* report) {
    // Without a depth pass the shadow map is never rendered nor sampled (kDepthMap = 0): a 1x1
    // stand-in keeps the descriptor set complete instead of shadowMapSize^2 texels per layer.
    const VkExtent2D extent = plan_.depthPass ? VkExtent2D{shadowMapSize_, shadowMapSize_} : VkExtent2D{1, 1};
    const uint32_t layers = plan_.depthPass ? cascades_ : 1;
    shadowMap_ = objects_.image(kDepthFormat, extent, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT,
                                VK_IMAGE_ASPECT_DEPTH_BIT, layers, /*arrayView*/ true);
    if (plan_.depthPass)
        for (uint32_t c = 0; c < layers; ++c) shadowLayers_.push_back(objects_.layerView(shadowMap_, VK_IMAGE_ASPECT_DEPTH_BIT, c));
    report->resources.push_back({plan_.depthPass ? "renderer.shadow_map" : "renderer.shadow_map (1x1 stand-in)",
                                 deviceBytes(objects_.device(), shadowMap_)});
    if (plan_.depthPass && layers > 1) {
        size_t perLayer = 0;  // every caster draw's instances, once per layer at most
        for (const Draw& d : packed_.draws) perLayer += d.caster ? d.instanceCount : 0;
        const size_t records = layers * std::max<size_t>(perLayer, 1);
        depthInstances_ = objects_.buffer(records * sizeof(InstanceRecord), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
        report->resources.push_back({"renderer.shadow_instances", deviceBytes(objects_.device(), depthInstances_)});
    }
    // Compare sampler: linear filtering gives the hardware 2x2 PCF; outside = lit (the shader checks
    // too). Without PCF the shadow test is ONE nearest tap (the fair counterpart of the light map's
    // one texelFetch); with PCF each of the 3x3 taps is a hardware-filtered 2x2 compare.
    VkSamplerCreateInfo info{.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = info.minFilter = settings.pcf ? VK_FILTER_LINEAR : VK_FILTER_NEAREST;
    info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    info.compareEnable = VK_TRUE;
    info.compareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
    shadowSampler_ = objects_.sampler(info);
}

// The stand-ins are never written by a frame but statically used by the main shader: give them
// their contents and read layout once.
void LightStage::prepareStandIns() {
    check(objects_.host().submitAndWait([&](VkCommandBuffer cmd) {
        const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        const VkClearColorValue emptyMap{{1.f, 1.f, 1.f, 0.f}};  // Zn = 1 > Zf = 0, count 0
        VkClearColorValue noLeaves{};                              // N = 0
        for (const auto& [image, value] : {std::pair{emptyLightMap_.image, emptyMap}, std::pair{emptyCountMap_.image, noLeaves}}) {
            host::imageBarrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                               VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_CLEAR_BIT,
                               VK_ACCESS_2_TRANSFER_WRITE_BIT);
            vkCmdClearColorImage(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &value, 1, &range);
            host::imageBarrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        }
        if (!plan_.depthPass)
            host::imageBarrier(cmd, shadowMap_.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    }), "light stage stand-ins");
}

void LightStage::setWind(const WindDesc& wind) {
    if (plan_.wind) wind_ = wind;
}

const LightFrame& LightStage::beginFrame(const std::vector<SceneLight>& lights, const CascadeView& view) {
    for (size_t k = 0; k < lights_.size() && k < lights.size(); ++k)
        lights_[k] = resolveLight(lights[k], sunColor_, packed_.all.lo, packed_.all.hi, foliageCentre_);
    view_ = view;
    const SceneLight& first = lights_.front();
    frame_.toLight = first.kind == LightType::Directional ? -glm::normalize(first.direction)
                                                          : glm::normalize(first.position - foliageCentre_);
    frame_.shadow = cascades_ == 1 ? fitShadowMap(frame_.toLight, packed_.casters, packed_.all, shadowMapSize_)
                                   : fitShadowCascades(frame_.toLight, view, packed_.all, shadowMapSize_, cascades_);
    if (depthInstances_.buffer) cullDepthCasters();
    return frame_;
}

namespace {

// Whether an object box placed by `record` reaches the layer's window (x, y of its clip space).
bool reachesWindow(const Bounds& box, const InstanceRecord& record, const glm::mat4& viewProj) {
    glm::vec2 lo(INFINITY), hi(-INFINITY);
    for (int c = 0; c < 8; ++c) {
        const glm::vec4 p((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y, (c & 4) ? box.hi.z : box.lo.z, 1.f);
        const glm::vec4 world(glm::dot(record.rows[0], p), glm::dot(record.rows[1], p), glm::dot(record.rows[2], p), 1.f);
        const glm::vec2 clip(viewProj * world);
        lo = glm::min(lo, clip);
        hi = glm::max(hi, clip);
    }
    return lo.x <= 1.f && hi.x >= -1.f && lo.y <= 1.f && hi.y >= -1.f;
}

}  // namespace

// The engine's usual per-cascade culling, so the cascaded depth map (the forest baseline) draws
// what its layer covers, as Canopy's light pass does.
void LightStage::cullDepthCasters() {
    auto* out = static_cast<InstanceRecord*>(depthInstances_.mapped);
    const size_t draws = packed_.draws.size();
    depthRanges_.assign(frame_.shadow.count * draws, {0u, 0u});
    uint32_t next = 0;
    for (uint32_t c = 0; c < frame_.shadow.count; ++c)
        for (size_t d = 0; d < draws; ++d) {
            const Draw& draw = packed_.draws[d];
            if (!draw.caster || draw.objectBounds.empty()) continue;
            const uint32_t first = next;
            for (uint32_t i = draw.firstInstance; i < draw.firstInstance + draw.instanceCount; ++i)
                if (reachesWindow(draw.objectBounds, packed_.instances[i], frame_.shadow.viewProj[c])) out[next++] = packed_.instances[i];
            depthRanges_[c * draws + d] = {first, next - first};
        }
}

ImageState LightStage::lightMapConsumer() {
    ImageState consumer;
    consumer.layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    consumer.stage = VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
    consumer.access = VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
    return consumer;
}

namespace {

bool sameLight(const LightDesc& a, const LightDesc& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The Canopy light of a resolved scene light. A spot's inner cone (full strength) is
// kSpotInnerConeFraction of the outer; the main pass's cone is the module's (canopySpotCone).
LightDesc canopyLight(const SceneLight& light) {
    LightDesc d;
    d.type = light.kind;
    for (int k = 0; k < 3; ++k) d.position[k] = light.position[k], d.direction[k] = light.direction[k];
    d.range = light.range.value_or(1.f);
    d.outerConeDegrees = light.halfAngleDegrees;
    d.innerConeDegrees = kSpotInnerConeFraction * light.halfAngleDegrees;
    return d;
}

}  // namespace

void LightStage::recordLightPasses(VkCommandBuffer cmd) {
    const CascadeCamera camera = cascadeCamera(view_);
    // With level of detail every light's pass draws this frame's shading levels (LodStage::build builds
    // them without per-cascade detail, so a point light's six faces and a spot's layer read the same).
    static const std::vector<FoliageDraw> kNoDraws;
    const std::vector<FoliageDraw>& draws = passes_.empty() ? kNoDraws : lod_ ? lodDraws() : assets_->draws();
    for (size_t k = 0; k < passes_.size(); ++k) {
        Pass& pass = passes_[k];
        LightPassFrame frame;
        frame.light = canopyLight(lights_[k]);
        const bool follows = pass.kind == LightType::Directional && cascades_ > 1;
        // Rasterised every frame unless reuseLightMap and neither the light, the wind nor (with cascades)
        // the camera moved. With level of detail the camera also picks the levels drawn.
        if (reuseMap_ && pass.recorded && sameLight(pass.recordedLight, frame.light) &&
            ((!follows && !lod_) || sameView(pass.recordedView, view_)) &&
            (!plan_.wind || sameWind(pass.recordedWind, wind_)))
            continue;
        frame.camera = follows ? &camera : nullptr;  // one cascade: the map fitted to the foliage
        frame.draws = draws.data();
        frame.drawCount = uint32_t(draws.size());
        frame.consumer = lightMapConsumer();
        frame.wind = plan_.wind ? &wind_ : nullptr;  // null: every mesh at rest, no wind code
        const Result r = recordLightPassFrame(pass.pass, cmd, frame);
        if (r != Result::Success)
            throw std::runtime_error(std::string("canopy::recordLightPassFrame (") + lightTypeName(pass.kind) + ") failed (" +
                                     resultString(r) + "): " + messages_);
        pass.recorded = true;
        pass.recordedLight = frame.light;
        pass.recordedView = view_;
        pass.recordedWind = wind_;
    }
    fillShaderLights();
}

// Every light as scene_lights.glsl reads it; Canopy's shading block from the pass just recorded.
void LightStage::fillShaderLights() {
    frame_.lights = {};
    frame_.lights.count = glm::vec4(float(lights_.size()), 0.f, 0.f, 0.f);
    for (size_t k = 0; k < lights_.size() && k < kShaderMaxLights; ++k) {
        const SceneLight& light = lights_[k];
        ShaderLight& out = frame_.lights.lights[k];
        const float kind = float(uint32_t(light.kind));
        out.toLight = light.kind == LightType::Directional ? glm::vec4(-glm::normalize(light.direction), kind)
                                                           : glm::vec4(light.position, kind);
        out.color = glm::vec4(light.color.value_or(sunColor_), light.range.value_or(0.f));
        // The cone's angles are in Canopy's block (canopySpotCone reads them there).
        out.spot = glm::vec4(glm::normalize(light.direction), 0.f);
        // The inverse square stops growing within 1% of the scene's size of the light.
        out.falloff = glm::vec4(0.f, 0.01f * glm::length(packed_.all.hi - packed_.all.lo), 0.f, 0.f);
        if (k >= passes_.size()) continue;
        const LightCascadesInfo info = lightCascadesInfo(passes_[k].pass);
        std::memcpy(&out.canopy, &info.shading, sizeof out.canopy);
        if (k == 0) std::memcpy(&frame_.selfShadow, &info.selfShadow, sizeof frame_.selfShadow);
    }
}

VkDescriptorImageInfo LightStage::selfShadowMapBinding() const {
    const LightCascadesInfo info = selfShadowSlots_ > 0 ? lightCascadesInfo(passes_.front().pass) : LightCascadesInfo{};
    if (info.selfShadowArrayView == VK_NULL_HANDLE) return emptyMapBinding();
    return {info.sampler, info.selfShadowArrayView, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

VkDescriptorImageInfo LightStage::selfShadowCountBinding() const {
    const LightCascadesInfo info = selfShadowSlots_ > 0 ? lightCascadesInfo(passes_.front().pass) : LightCascadesInfo{};
    if (info.selfShadowCountArrayView == VK_NULL_HANDLE) return lightCountBinding(kShaderMaxLights);
    return {info.sampler, info.selfShadowCountArrayView, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

// The assets' draws with each LOD asset's replaced by its level groups (LodStage::build, this frame).
const std::vector<FoliageDraw>& LightStage::lodDraws() {
    lodLightDraws_.clear();
    for (size_t k = 0; k < assets_->draws().size(); ++k) {
        const FoliageDraw& whole = assets_->draws()[k];
        const int asset = lod_->assetOfSet(assets_->drawSet(k));
        if (asset < 0) {
            lodLightDraws_.push_back(whole);
            continue;
        }
        for (FoliageDraw d : lod_->draws(size_t(asset)).lightDraws()) {
            d.mesh = whole.mesh;
            d.selfShadowSlot = whole.selfShadowSlot;
            lodLightDraws_.push_back(d);
        }
        if (farTiles_)
            for (const uint32_t tile : lod_->drawnFarTiles(size_t(asset))) lodLightDraws_.push_back(farTiles_->draw(size_t(asset), tile));
    }
    return lodLightDraws_;
}

void LightStage::recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const {
    if (!plan_.depthPass) return;
    const VkImageAspectFlags depthAspect = VK_IMAGE_ASPECT_DEPTH_BIT;
    const VkPipelineStageFlags2 depthStages =
        VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    const uint32_t layers = uint32_t(shadowLayers_.size());
    host::imageBarrier(cmd, shadowMap_.image, depthAspect, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                       VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE, depthStages,
                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, layers);
    const VkPipelineLayout layout = scene.layouts.shadowPass;
    for (uint32_t c = 0; c < layers; ++c) {
        VkRenderingAttachmentInfo depth{.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        depth.imageView = shadowLayers_[c];
        depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        depth.clearValue.depthStencil = {1.f, 0};
        const VkRenderingInfo rendering{.sType = VK_STRUCTURE_TYPE_RENDERING_INFO, .renderArea = {{0, 0}, shadowMap_.extent},
                                        .layerCount = 1, .pDepthAttachment = &depth};
        vkCmdBeginRendering(cmd, &rendering);
        setViewport(cmd, shadowMap_.extent);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, scene.pipelines.shadowPass());
        scene.resources.bindGeometry(cmd);
        const bool culled = depthInstances_.buffer != VK_NULL_HANDLE;
        if (culled) {
            const VkDeviceSize zero = 0;
            vkCmdBindVertexBuffers(cmd, kBindingInstance, 1, &depthInstances_.buffer, &zero);
        }
        for (size_t k = 0; k < scene.packed.draws.size(); ++k) {
            const Draw& d = scene.packed.draws[k];
            if (!d.caster) continue;
            const std::pair<uint32_t, uint32_t> range =
                culled ? depthRanges_[c * scene.packed.draws.size() + k] : std::make_pair(d.firstInstance, d.instanceCount);
            if (range.second == 0) continue;
            DrawPush push = d.push;
            push.lightViewProj = frame_.shadow.viewProj[c];
            const VkDescriptorSet set = scene.resources.textureSet(d);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, kSetTexture, 1, &set, 0, nullptr);
            vkCmdPushConstants(cmd, layout, SceneLayouts::kPush.stageFlags, 0, sizeof push, &push);
            vkCmdDrawIndexed(cmd, d.indexCount, range.second, d.firstIndex, d.vertexOffset, range.first);
        }
        vkCmdEndRendering(cmd);
    }
    host::imageBarrier(cmd, shadowMap_.image, depthAspect, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                       VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                       VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT, layers);
}

VkDescriptorImageInfo LightStage::shadowMapBinding() const {
    return {shadowSampler_, shadowMap_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

VkDescriptorImageInfo LightStage::lightMapBinding(uint32_t k) const {
    if (k >= passes_.size()) return {nearestSampler_, emptyLightMap_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const LightCascadesInfo info = lightCascadesInfo(passes_[k].pass);
    return {info.sampler, info.arrayView, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

VkDescriptorImageInfo LightStage::lightCountBinding(uint32_t k) const {
    const LightCascadesInfo info = k < passes_.size() ? lightCascadesInfo(passes_[k].pass) : LightCascadesInfo{};
    if (info.countArrayView == VK_NULL_HANDLE) return {nearestSampler_, emptyCountMap_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    return {info.sampler, info.countArrayView, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

bool LightStage::stencilCounts() const { return !passes_.empty() && isStencilEncoding(encoding_); }

LightMapInfo LightStage::firstLayerInfo() const {
    LightMapInfo out{};
    if (passes_.empty()) return out;
    const LightCascadesInfo info = lightCascadesInfo(passes_.front().pass);
    out.image = info.image;
    out.view = info.arrayView;
    out.sampler = info.sampler;
    out.layout = info.layout;
    out.extent = info.extent;
    out.encoding = info.encoding;
    out.format = info.format;
    out.countScale = info.countScale;
    out.countImage = info.countImage;
    out.countView = info.countArrayView;
    out.countFormat = info.countFormat;
    std::memcpy(out.worldToLight, info.cascades[0].worldToLight, sizeof out.worldToLight);
    std::memcpy(out.lightDirection, info.lightDirection, sizeof out.lightDirection);
    return out;
}

LightPassOutcome LightStage::outcome(uint64_t frames) const {
    LightPassOutcome o;
    o.created = !passes_.empty();
    o.countWeighting = o.created && assets_->countWeighting();
    for (const Pass& p : passes_) o.rasters += lightPassRasterCount(p.pass);
    o.frames = frames;
    o.encoding = encoding_;
    o.encodingFallback = encodingFallback_;
    if (o.created) {
        const LightCascadesInfo info = lightCascadesInfo(passes_.front().pass);
        for (uint32_t c = 0; c < info.cascadeCount; ++c) {
            FeatureReport::MapLayer layer;
            std::memcpy(layer.worldToLight, info.cascades[c].worldToLight, sizeof layer.worldToLight);
            layer.splitDistance = info.cascades[c].splitDistance;
            layer.texelSize = info.cascades[c].texelSize;
            o.firstLightLayers.push_back(layer);
        }
    }
    return o;
}

}  // namespace canopy::render
