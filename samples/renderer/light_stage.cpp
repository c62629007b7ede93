#include "light_stage.h"

#include <canopy/lighting.h>
#include <canopy/scene_wind.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "camera.h"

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

}  // namespace

LightStage::LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
                       const RenderSettings& settings, FeatureReport* report)
    : objects_(host), packed_(packed), plan_(plan), shadowMapSize_(settings.shadowMapSize), sunColor_(settings.lightColor) {
    Bounds foliage;
    for (const scene::Primitive& p : scene.primitives)
        if (p.surface == scene::SurfaceClass::Foliage)
            for (const glm::vec3& q : p.positions) foliage.add(q);
    foliageCentre_ = foliage.empty() ? 0.5f * (packed.all.lo + packed.all.hi) : 0.5f * (foliage.lo + foliage.hi);
    for (const SceneLight& light : createdLights(settings))
        lights_.push_back(resolveLight(light, sunColor_, packed.all.lo, packed.all.hi, foliageCentre_));
    const float model = float(int(settings.model));  // FrameUniforms::canopy.y (scene_frame.glsl)
    createEmptyLightMap(report);
    if (plan.lightPass) {
        canopy_ = std::make_unique<CanopyLightPasses>(host, scene, lights_, settings, plan.translucentLeaves, plan.wind, report);
        const float alpha = meanLeafTransparency(scene);
        canopyParams_ = glm::vec4(1.f, model, alpha, scene.hasBakedAmbient() ? 1.f : 0.f);
        receiverLogOverOpacity_ = canopy::leafLogOverOpacity(alpha);
    } else if (plan.canopyLighting) {
        // Canopy with nothing to shadow (no foliage / no direct term).
        canopyParams_ = glm::vec4(1.f, model, kDefaultLeafTransparency, 0.f);
        receiverLogOverOpacity_ = canopy::leafLogOverOpacity(kDefaultLeafTransparency);
    }
    createShadowMap(settings, report);
    prepareStandIns();
    setLights(lights_);
}

// The Canopy passes go first, before the objects (and the empty map) they were created beside.
LightStage::~LightStage() { canopy_.reset(); }

void LightStage::setWind(const WindDesc& wind) {
    if (plan_.wind && canopy_) canopy_->setWind(wind);
}

void LightStage::createEmptyLightMap(FeatureReport* report) {
    // Bound to every light slot without a map: Zn = 1 > Zf = 0, count 0 ("no foliage here").
    emptyLightMap_ = objects_.image(VK_FORMAT_R32G32B32A32_SFLOAT, {1, 1},
                                    VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
    report->resources.push_back({"renderer.empty_light_map", deviceBytes(objects_.device(), emptyLightMap_)});
    VkImageViewCreateInfo view{.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.image = emptyLightMap_.image;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
    view.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    check(vkCreateImageView(objects_.device(), &view, nullptr, &emptyLightMapArray_), "vkCreateImageView (empty light map)");
    objects_.add([device = objects_.device(), v = emptyLightMapArray_] { vkDestroyImageView(device, v, nullptr); });
    VkSamplerCreateInfo info{.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = info.minFilter = VK_FILTER_NEAREST;
    info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    nearestSampler_ = objects_.sampler(info);
}

void LightStage::createShadowMap(const RenderSettings& settings, FeatureReport* report) {
    // Without a depth pass the shadow map is never rendered nor sampled (kDepthMap = 0): a 1x1
    // stand-in keeps the descriptor set complete instead of shadowMapSize^2 texels.
    const VkExtent2D extent = plan_.depthPass ? VkExtent2D{shadowMapSize_, shadowMapSize_} : VkExtent2D{1, 1};
    shadowMap_ = objects_.image(kDepthFormat, extent,
                                VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT,
                                VK_IMAGE_ASPECT_DEPTH_BIT);
    report->resources.push_back({plan_.depthPass ? "renderer.shadow_map" : "renderer.shadow_map (1x1 stand-in)",
                                 deviceBytes(objects_.device(), shadowMap_)});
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
        host::imageBarrier(cmd, emptyLightMap_.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                           VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
        const VkClearColorValue empty{{1.f, 1.f, 1.f, 0.f}};  // Zn = 1 > Zf = 0, count 0
        const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        vkCmdClearColorImage(cmd, emptyLightMap_.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &empty, 1, &range);
        host::imageBarrier(cmd, emptyLightMap_.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_CLEAR_BIT,
                           VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                           VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        if (!plan_.depthPass)
            host::imageBarrier(cmd, shadowMap_.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    }), "light stage stand-ins");
}

void LightStage::setLights(const std::vector<SceneLight>& lights) {
    for (size_t k = 0; k < lights_.size() && k < lights.size(); ++k)
        lights_[k] = resolveLight(lights[k], sunColor_, packed_.all.lo, packed_.all.hi, foliageCentre_);
    const SceneLight& first = lights_.front();
    frame_.toLight = first.kind == LightKind::Directional ? -glm::normalize(first.direction)
                                                          : glm::normalize(first.position - foliageCentre_);
    fitShadowMap(frame_.toLight);
    if (canopy_) canopy_->place(lights_);
}

void LightStage::recordLightPasses(VkCommandBuffer cmd) {
    if (canopy_) canopy_->record(cmd);
    fillShaderLights();
}

// Every light as scene_lights.glsl reads it; Canopy's shading block from the pass just recorded.
void LightStage::fillShaderLights() {
    frame_.lights = {};
    frame_.lights.count = glm::vec4(float(lights_.size()), 0.f, 0.f, 0.f);
    frame_.worldToLight = glm::mat4(1.f);
    for (size_t k = 0; k < lights_.size() && k < kShaderMaxLights; ++k) {
        const SceneLight& light = lights_[k];
        ShaderLight& out = frame_.lights.lights[k];
        const float kind = float(uint32_t(light.kind));
        out.toLight = light.kind == LightKind::Directional ? glm::vec4(-glm::normalize(light.direction), kind)
                                                           : glm::vec4(light.position, kind);
        out.color = glm::vec4(*light.color, light.range.value_or(0.f));
        const float outer = glm::radians(light.halfAngleDegrees), inner = 0.8f * outer;
        out.spot = glm::vec4(glm::normalize(light.direction), std::cos(outer));
        // The inverse square stops growing within 1% of the scene's size of the light.
        out.falloff = glm::vec4(std::cos(inner), 0.01f * glm::length(packed_.all.hi - packed_.all.lo), 0.f, 0.f);
        if (!canopy_) continue;
        const LightCascadesInfo info = canopy_->info(uint32_t(k));
        std::memcpy(&out.canopy, &info.shading, sizeof out.canopy);
        if (k == 0) std::memcpy(&frame_.worldToLight[0][0], info.cascades[0].worldToLight, sizeof(glm::mat4));
    }
}

// Orthographic along the light: x/y fitted to the casters, depth to the whole scene (receivers included).
void LightStage::fitShadowMap(const glm::vec3& toLight) {
    const Bounds& all = packed_.all;
    const Bounds& fit = packed_.casters.empty() ? all : packed_.casters;
    const glm::vec3 center = 0.5f * (all.lo + all.hi);
    const float radius = std::max(0.5f * glm::length(all.hi - all.lo), 1e-3f);
    const glm::vec3 lightUp = std::abs(toLight.y) > 0.99f ? glm::vec3(0.f, 0.f, 1.f) : glm::vec3(0.f, 1.f, 0.f);
    const glm::mat4 lightView = glm::lookAt(center + toLight * radius * 2.f, center, lightUp);
    Bounds window, depth;
    for (int corner = 0; corner < 8; ++corner) {
        auto pick = [corner](const Bounds& b) {
            return glm::vec3((corner & 1) ? b.hi.x : b.lo.x, (corner & 2) ? b.hi.y : b.lo.y, (corner & 4) ? b.hi.z : b.lo.z);
        };
        window.add(glm::vec3(lightView * glm::vec4(pick(fit), 1.f)));
        depth.add(glm::vec3(lightView * glm::vec4(pick(all), 1.f)));
    }
    const float pad = 0.02f * std::max(window.hi.x - window.lo.x, window.hi.y - window.lo.y) + 1e-3f;
    const glm::vec3 lo = window.lo - glm::vec3(pad), hi = window.hi + glm::vec3(pad);
    const float depthNear = -depth.hi.z - pad, depthFar = -depth.lo.z + pad;
    frame_.shadowViewProj = orthoVk(lo.x, hi.x, lo.y, hi.y, depthNear, depthFar) * lightView;
    const float texelWorld = std::max(hi.x - lo.x, hi.y - lo.y) / float(shadowMapSize_);
    frame_.normalOffset = 1.5f * texelWorld;
    frame_.depthBias = 2.f * texelWorld / (depthFar - depthNear);
}

void LightStage::recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const {
    if (!plan_.depthPass) return;
    const VkImageAspectFlags depthAspect = VK_IMAGE_ASPECT_DEPTH_BIT;
    const VkPipelineStageFlags2 depthStages =
        VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    host::imageBarrier(cmd, shadowMap_.image, depthAspect, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                       VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE, depthStages,
                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
    VkRenderingAttachmentInfo depth{.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    depth.imageView = shadowMap_.view;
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
    const VkPipelineLayout layout = scene.layouts.shadowPass;
    for (const Draw& d : scene.packed.draws) {
        if (!d.caster) continue;
        DrawPush push = d.push;
        push.lightViewProj = frame_.shadowViewProj;
        const VkDescriptorSet set = scene.resources.textureSet(d.texture);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, kSetTexture, 1, &set, 0, nullptr);
        vkCmdPushConstants(cmd, layout, SceneLayouts::kPush.stageFlags, 0, sizeof push, &push);
        vkCmdDrawIndexed(cmd, d.indexCount, 1, d.firstIndex, d.vertexOffset, 0);
    }
    vkCmdEndRendering(cmd);
    host::imageBarrier(cmd, shadowMap_.image, depthAspect, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                       VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                       VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
}

VkDescriptorImageInfo LightStage::shadowMapBinding() const {
    return {shadowSampler_, shadowMap_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

VkDescriptorImageInfo LightStage::lightMapBinding(uint32_t k) const {
    if (!canopy_ || k >= canopy_->count()) return {nearestSampler_, emptyLightMapArray_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    return canopy_->binding(k);
}

const LightPass* LightStage::lightPass(uint32_t k) const { return canopy_ && k < canopy_->count() ? canopy_->pass(k) : nullptr; }

LightPassOutcome LightStage::outcome(uint64_t frames) const {
    if (canopy_) return canopy_->outcome(frames);
    LightPassOutcome o;
    o.frames = frames;
    return o;
}

}  // namespace canopy::render
