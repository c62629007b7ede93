#include "main_pass.h"

#include <canopy/canopy_layouts.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "camera.h"
#include "impostor_stage.h"
#include "lod_stage.h"

namespace canopy::render {

MainPass::MainPass(host::VulkanHost& host, const SceneLayouts& layouts, const PackedScene& packed, const FramePlan& plan,
                   const RenderSettings& settings, FeatureReport* report)
    : objects_(host), packed_(packed), plan_(plan), settings_(settings) {
    createTargets(report);
    createHistory(report);
    createFrameState(layouts.frameSet, report);
    // The growth and fade stream's one zero record (stride 0 without level of detail; createLod replaces it).
    lodValues_ = objects_.buffer(sizeof(LodInstance), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    *static_cast<LodInstance*>(lodValues_.mapped) = LodInstance{};
}

void MainPass::createHistory(FeatureReport* report) {
    if (!plan_.temporalV) return;
    const VkPhysicalDeviceLimits& limits = objects_.host().properties().limits;
    if (limits.maxColorAttachments < kTemporalColorAttachments)
        throw std::runtime_error("temporal V needs " + std::to_string(kTemporalColorAttachments) +
                                 " colour attachments; the device offers " + std::to_string(limits.maxColorAttachments));
    const VkImageUsageFlags usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
    for (uint32_t set = 0; set < 2; ++set) {
        HistorySet& h = history_[set];
        const std::string suffix = set == 0 ? "_a" : "_b";
        h.visibility = objects_.image(kTemporalVisibilityFormat, targets_.extent, usage, VK_IMAGE_ASPECT_COLOR_BIT, 1, true);
        report->resources.push_back({"renderer.temporal_v" + suffix, deviceBytes(objects_.device(), h.visibility)});
        if (plan_.lightCount > kAovLightsPerAttachment) {
            h.visibility4 = objects_.image(kTemporalVisibilityFormat, targets_.extent, usage, VK_IMAGE_ASPECT_COLOR_BIT, 1, true);
            report->resources.push_back({"renderer.temporal_v_1" + suffix, deviceBytes(objects_.device(), h.visibility4)});
        }
        h.position = objects_.image(kTemporalPositionFormat, targets_.extent, usage, VK_IMAGE_ASPECT_COLOR_BIT, 1, true);
        report->resources.push_back({"renderer.temporal_position" + suffix, deviceBytes(objects_.device(), h.position)});
    }
    for (uint32_t location = 0; location < kTemporalColorAttachments; ++location) {
        if (!temporalGapLocation(location, settings_.aovs, plan_.lightCount)) continue;
        historyGaps_.push_back({location, objects_.image(kTemporalGapFormat, targets_.extent,
                                                         VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                                                         VK_IMAGE_ASPECT_COLOR_BIT)});
        report->resources.push_back({"renderer.temporal_gap_" + std::to_string(location),
                                     deviceBytes(objects_.device(), historyGaps_.back().second)});
    }
}

void MainPass::createTargets(FeatureReport* report) {
    targets_.extent = {settings_.width, settings_.height};
    targets_.color.image = objects_.image(kColorFormat, targets_.extent,
                                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                          VK_IMAGE_ASPECT_COLOR_BIT);
    targets_.depth.image =
        objects_.image(kDepthFormat, targets_.extent, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
    report->resources.push_back({"renderer.color", deviceBytes(objects_.device(), targets_.color.image)});
    report->resources.push_back({"renderer.depth", deviceBytes(objects_.device(), targets_.depth.image)});
    if (!settings_.aovs) return;
    // Position, normal, then one visibility attachment per kAovLightsPerAttachment lights.
    static const char* const kNames[] = {"aov_position", "aov_normal", "aov_visibility", "aov_visibility_1"};
    const uint32_t count = 2 + aovVisibilityAttachments(plan_.lightCount);
    for (uint32_t i = 0; i < count; ++i) {
        const char* name = kNames[i];
        targets_.aovs.push_back({name, objects_.image(kColorFormat, targets_.extent,
                                                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                                      VK_IMAGE_ASPECT_COLOR_BIT)});
        report->resources.push_back({std::string("renderer.") + name, deviceBytes(objects_.device(), targets_.aovs.back().image)});
    }
}

void MainPass::createFrameState(VkDescriptorSetLayout frameSetLayout, FeatureReport* report) {
    frame_.uniforms = objects_.buffer(sizeof(FrameUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    frame_.lights = objects_.buffer(sizeof(SceneLightsBlock), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    report->resources.push_back({"renderer.frame_uniforms", deviceBytes(objects_.device(), frame_.uniforms)});
    report->resources.push_back({"renderer.light_uniforms", deviceBytes(objects_.device(), frame_.lights)});
    const VkDescriptorPool pool = objects_.descriptorPool(
        1, {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1 + 2 * kShaderMaxLights + kTemporalHistoryImages + 2},
            {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 2},
            {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2}});   // the wind weights, the neighbours' sun
    frame_.frameSet = objects_.allocateSets(pool, {frameSetLayout}).front();
    const VkDescriptorBufferInfo uniforms{frame_.uniforms.buffer, 0, sizeof(FrameUniforms)};
    const VkDescriptorBufferInfo lights{frame_.lights.buffer, 0, sizeof(SceneLightsBlock)};
    const VkWriteDescriptorSet writes[2] = {
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingFrameUniforms,
         .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, .pBufferInfo = &uniforms},
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingLights,
         .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, .pBufferInfo = &lights}};
    vkUpdateDescriptorSets(objects_.device(), 2, writes, 0, nullptr);
}

namespace {
void writeStorageBuffer(VkDevice device, VkDescriptorSet set, uint32_t binding, const VkDescriptorBufferInfo& buffer) {
    const VkWriteDescriptorSet write{.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = set, .dstBinding = binding,
                                     .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, .pBufferInfo = &buffer};
    vkUpdateDescriptorSets(device, 1, &write, 0, nullptr);
}
}  // namespace

void MainPass::bindWindVertices(const VkDescriptorBufferInfo& windVertices) {
    writeStorageBuffer(objects_.device(), frame_.frameSet, kBindingWindVertices, windVertices);
}

void MainPass::bindNeighbourSun(const VkDescriptorBufferInfo& neighbourSun) {
    writeStorageBuffer(objects_.device(), frame_.frameSet, kBindingNeighbourSun, neighbourSun);
}

void MainPass::prepareFrame(const Camera& camera, const FrameLighting& lighting, const LightStage& lights) {
    const RenderSettings& s = settings_;
    const LightFrame& light = lighting.light;
    FrameUniforms u{};
    u.viewProj = cameraViewProj(camera, float(s.width) / float(s.height), packed_.all.lo, packed_.all.hi);
    // Temporal V: this frame writes one history set and reads the other, which holds last frame's
    // surfaces from the second frame on. The tolerance: temporalRejectPixels footprints of a pixel at
    // distance 1 (the height of the view at distance 1 over the image's rows).
    historyWrite_ = uint32_t(historyFrames_ % 2);
    historyValid_ = plan_.temporalV && historyFrames_ > 0;
    if (plan_.temporalV) {
        const float pixelAtUnitDistance = 2.f * std::tan(glm::radians(camera.fovYDegrees) * 0.5f) / float(s.height);
        u.prevViewProj = historyValid_ ? previousViewProj_ : u.viewProj;
        u.temporal = glm::vec4(s.temporalAlpha, historyValid_ ? 1.f : 0.f, s.temporalRejectPixels * pixelAtUnitDistance, 0.f);
        previousViewProj_ = u.viewProj;
        ++historyFrames_;
    }
    for (uint32_t c = 0; c < kMaxShadowCascades; ++c) {
        u.shadowViewProj[c] = light.shadow.viewProj[c];
        u.shadowParams[c] = light.shadow.params[c];
    }
    u.cameraPosition = glm::vec4(camera.position, float(light.shadow.count));
    u.toLight = glm::vec4(light.toLight, 0.f);
    u.lightColor = glm::vec4(lighting.lightColor, 0.f);
    u.ambientColor = glm::vec4(s.ambientColor, lights.receiverLogOverOpacity());
    u.options = glm::vec4(s.pcf ? 1.f : 0.f, float(int(s.terms)), lights.crownLeavesOnRay(), plan_.depthPass ? 1.f : 0.f);
    u.crownLayer = lights.crownLayer();
    u.crownSphere = lights.crownSphere();
    u.crownSkyTransmittance = glm::vec4(lights.crownSkyTransmittance(), lights.crownsAlongSunRay() ? 1.f : 0.f);
    if (plan_.crownNeighbours) {
        u.crownNeighbours = lights.crownNeighbours(light.toLight);
        u.crownBounceSky = lights.crownBounceSky();
    }
    u.canopy = lights.canopyParams();
    u.windDirection = lighting.wind.direction;
    u.windPhases = lighting.wind.phases;
    u.selfShadow = light.selfShadow;
    std::memcpy(frame_.uniforms.mapped, &u, sizeof u);
    std::memcpy(frame_.lights.mapped, &light.lights, sizeof light.lights);

    // The maps are rebound every frame: a light map replaced by resizeLightMap has a new view.
    const VkDescriptorImageInfo shadow = lights.shadowMapBinding();
    VkDescriptorImageInfo maps[kShaderMaxLights], counts[kShaderMaxLights];
    for (uint32_t k = 0; k < kShaderMaxLights; ++k) maps[k] = lights.lightMapBinding(k), counts[k] = lights.lightCountBinding(k);
    const VkDescriptorImageInfo selfMaps = lights.selfShadowMapBinding(), selfCounts = lights.selfShadowCountBinding();
    const VkWriteDescriptorSet writes[5] = {
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingShadowMap,
         .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &shadow},
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingLightMaps,
         .descriptorCount = kShaderMaxLights, .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = maps},
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingLightCounts,
         .descriptorCount = kShaderMaxLights, .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = counts},
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingSelfShadowMaps,
         .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &selfMaps},
        {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet, .dstBinding = kBindingSelfShadowCounts,
         .descriptorCount = 1, .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &selfCounts}};
    // The history last frame wrote (the empty map where there is none: without temporal V, or the
    // second V image with at most 4 lights; the shader reads them only under temporal_v).
    const VkDescriptorImageInfo empty = lights.emptyMapBinding();
    VkDescriptorImageInfo history[kTemporalHistoryImages] = {empty, empty, empty};
    if (plan_.temporalV) {
        const HistorySet& read = history_[1 - historyWrite_];
        history[0] = {empty.sampler, read.visibility.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        if (read.visibility4.image) history[1] = {empty.sampler, read.visibility4.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        history[2] = {empty.sampler, read.position.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    }
    const VkWriteDescriptorSet historyWrite{.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = frame_.frameSet,
                                            .dstBinding = kBindingTemporalHistory, .descriptorCount = kTemporalHistoryImages,
                                            .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = history};
    vkUpdateDescriptorSets(objects_.device(), 5, writes, 0, nullptr);
    vkUpdateDescriptorSets(objects_.device(), 1, &historyWrite, 0, nullptr);
}

namespace {

VkRenderingAttachmentInfo colorAttachment(VkImageView view, const VkClearColorValue& clear) {
    VkRenderingAttachmentInfo a{.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    a.imageView = view;
    a.imageLayout = MainPass::kColorLayout;
    a.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    a.clearValue.color = clear;
    return a;
}

std::vector<VkImage> imagesOf(const host::HostImage* const* images, size_t count) {
    std::vector<VkImage> out;
    for (size_t i = 0; i < count; ++i)
        if (images[i]->image) out.push_back(images[i]->image);
    return out;
}

}  // namespace

void MainPass::recordHistoryBarriers(VkCommandBuffer cmd) const {
    const HistorySet &write = history_[historyWrite_], &read = history_[1 - historyWrite_];
    const host::HostImage* written[3] = {&write.visibility, &write.visibility4, &write.position};
    const host::HostImage* sampled[3] = {&read.visibility, &read.visibility4, &read.position};
    // This frame's set: its old contents are dropped (the pass clears it); last frame sampled it.
    for (VkImage image : imagesOf(written, 3))
        host::imageBarrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, kColorLayout,
                           VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    // The stand-ins: nothing kept (their load and store ops are DONT_CARE).
    for (const auto& [location, image] : historyGaps_)
        host::imageBarrier(cmd, image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, kColorLayout,
                           VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                           VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    // Last frame's set: its attachment writes made visible to this frame's fragment shader. On the
    // first frame it holds nothing (never read: temporal.y = 0) but must be in the sampled layout.
    for (VkImage image : imagesOf(sampled, 3))
        host::imageBarrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, historyValid_ ? kColorLayout : VK_IMAGE_LAYOUT_UNDEFINED,
                           VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           historyValid_ ? VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT : VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
}

// The history attachments at their fixed locations (kTemporalLocation*), the stand-ins
// between the AOVs' and them. Clears: V = 1, position w = 0 (nothing: never accepted as history).
void MainPass::appendHistoryAttachments(std::vector<VkRenderingAttachmentInfo>* attachments) const {
    attachments->resize(kTemporalColorAttachments, VkRenderingAttachmentInfo{.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO});
    const HistorySet& write = history_[historyWrite_];
    const VkClearColorValue unshadowed{{1.f, 1.f, 1.f, 1.f}}, nothing{{0.f, 0.f, 0.f, 0.f}};
    (*attachments)[kTemporalLocationVisibility] = colorAttachment(write.visibility.view, unshadowed);
    if (write.visibility4.image) (*attachments)[kTemporalLocationVisibility4] = colorAttachment(write.visibility4.view, unshadowed);
    (*attachments)[kTemporalLocationPosition] = colorAttachment(write.position.view, nothing);
    for (const auto& [location, image] : historyGaps_) {
        VkRenderingAttachmentInfo& gap = (*attachments)[location];
        gap = colorAttachment(image.view, nothing);
        gap.loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
        gap.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    }
}

void MainPass::beginRendering(VkCommandBuffer cmd) const {
    std::vector<const RenderTarget*> colors{&targets_.color};
    for (const RenderTarget& t : targets_.aovs) colors.push_back(&t);
    for (const RenderTarget* t : colors)
        host::imageBarrier(cmd, t->image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, kColorLayout,
                           VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    host::imageBarrier(cmd, targets_.depth.image.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                       VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                       VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
    std::vector<VkRenderingAttachmentInfo> attachments;
    attachments.push_back(
        colorAttachment(targets_.color.image.view, {{settings_.background.r, settings_.background.g, settings_.background.b, 0.f}}));
    // AOV clears: nothing there (class 0, zero position and normal), V = 1 (unshadowed).
    for (size_t i = 0; i < targets_.aovs.size(); ++i)
        attachments.push_back(colorAttachment(targets_.aovs[i].image.view, i + kAovLocationPosition >= kAovLocationVisibility
                                                                     ? VkClearColorValue{{1.f, 1.f, 1.f, 1.f}}
                                                                     : VkClearColorValue{{0.f, 0.f, 0.f, 0.f}}));
    if (plan_.temporalV) {
        recordHistoryBarriers(cmd);
        appendHistoryAttachments(&attachments);
    }
    VkRenderingAttachmentInfo depth{.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    depth.imageView = targets_.depth.image.view;
    depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
    depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    depth.clearValue.depthStencil = {1.f, 0};
    const VkRenderingInfo rendering{.sType = VK_STRUCTURE_TYPE_RENDERING_INFO, .renderArea = {{0, 0}, targets_.extent},
                                    .layerCount = 1, .colorAttachmentCount = uint32_t(attachments.size()),
                                    .pColorAttachments = attachments.data(), .pDepthAttachment = &depth};
    vkCmdBeginRendering(cmd, &rendering);
    setViewport(cmd, targets_.extent);
}

void MainPass::createLod(const LodStage& lod, FeatureReport* report) {
    lodAssetOfDraw_.assign(packed_.draws.size(), -1);
    const size_t vertices = std::max<size_t>(packed_.vertices.size(), 1);
    leafCentres_ = objects_.buffer(vertices * sizeof(glm::vec3), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    auto* centres = static_cast<glm::vec3*>(leafCentres_.mapped);
    for (size_t v = 0; v < packed_.vertices.size(); ++v) centres[v] = packed_.vertices[v].position;
    size_t records = 0;
    for (size_t k = 0; k < packed_.draws.size(); ++k) {
        const Draw& d = packed_.draws[k];
        for (size_t a = 0; a < lod.scene().assets.size(); ++a) {
            const SceneLod::Asset& asset = lod.scene().assets[a];
            if (d.primitive != asset.primitive) continue;
            lodAssetOfDraw_[k] = int(a);
            std::memcpy(centres + d.vertexOffset, asset.leafCentres.data(), asset.leafCentres.size() * sizeof(glm::vec3));
        }
        if (d.firstInstance > 0) records += d.instanceCount;  // an instance set's: culled per frame
    }
    // A set's draws share its instance records (PackedScene::setFirstInstance): the trunk of LOD asset
    // a is the draw whose first instance is a's foliage draw's.
    setAssetOfDraw_.assign(packed_.draws.size(), -1);
    for (size_t k = 0; k < packed_.draws.size(); ++k)
        for (size_t f = 0; f < packed_.draws.size() && packed_.draws[k].instanceCount > 1; ++f)
            if (lodAssetOfDraw_[f] >= 0 && packed_.draws[f].firstInstance == packed_.draws[k].firstInstance)
                setAssetOfDraw_[k] = lodAssetOfDraw_[f];
    // Every draw reads its records here under LOD (the growth and fade stream beside them has one
    // stride): [0] the identity, the world-space primitives', then this frame's instances.
    ++records;
    lodInstances_ = objects_.buffer(records * sizeof(InstanceRecord), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    lodValues_ = objects_.buffer(records * sizeof(LodInstance), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    static_cast<InstanceRecord*>(lodInstances_.mapped)[0] = packed_.instances[0];
    static_cast<LodInstance*>(lodValues_.mapped)[0] = LodInstance{};
    report->resources.push_back({"renderer.lod_leaf_centres", deviceBytes(objects_.device(), leafCentres_)});
    report->resources.push_back({"renderer.lod_instances", deviceBytes(objects_.device(), lodInstances_)});
    report->resources.push_back({"renderer.lod_instance_values", deviceBytes(objects_.device(), lodValues_)});
}

namespace {

bool inView(const ViewFrustum& frustum, const InstanceRecord& record, const Bounds& box) {
    glm::vec3 centre;
    float radius = 0.f;
    instanceSphere(record.rows, box.lo, box.hi, &centre, &radius);
    return frustum.holds(centre, radius);
}

}  // namespace

void MainPass::prepareLod(const LodStage& lod, const ViewFrustum& frustum, const std::vector<std::vector<float>>* impostorFades,
                          const std::vector<std::vector<uint8_t>>* trunkless) {
    frameDraws_.clear();
    auto* out = static_cast<InstanceRecord*>(lodInstances_.mapped);
    auto* values = static_cast<LodInstance*>(lodValues_.mapped);
    uint32_t next = 1, instanced = 0;  // [0]: the identity (createLod)
    for (size_t k = 0; k < packed_.draws.size(); ++k) {
        const Draw& d = packed_.draws[k];
        if (lodAssetOfDraw_[k] < 0) {
            if (d.firstInstance == 0) {  // world space: the identity record
                frameDraws_.push_back(d);
                continue;
            }
            // An instanced set's other draws (trunks): the instances in view, less the far tier's
            // trunkless; a set drawn once as it is.
            const std::vector<uint8_t>* dropped = trunkless && setAssetOfDraw_[k] >= 0 ? &(*trunkless)[size_t(setAssetOfDraw_[k])] : nullptr;
            const bool culled = d.instanceCount > 1;
            Draw part = d;
            part.firstInstance = next;
            for (uint32_t i = 0; i < d.instanceCount; ++i) {
                const InstanceRecord& r = packed_.instances[d.firstInstance + i];
                if (culled && ((dropped && (*dropped)[i]) || !inView(frustum, r, d.objectBounds))) continue;
                values[next] = LodInstance{};
                out[next++] = r;
            }
            part.instanceCount = next - part.firstInstance;
            if (culled) instanced += part.instanceCount;
            if (part.instanceCount > 0) frameDraws_.push_back(part);
            continue;
        }
        const LodDraws& groups = lod.draws(size_t(lodAssetOfDraw_[k]));
        const uint32_t leafCount = lod.scene().assets[size_t(lodAssetOfDraw_[k])].lod.leafCount;
        const std::vector<float>* fades = impostorFades ? &(*impostorFades)[size_t(lodAssetOfDraw_[k])] : nullptr;
        for (const LodShadingGroup& g : groups.shadingGroups()) {
            Draw part = d;
            // Full detail keeps every triangle of the primitive (a leaf-less triangle included).
            part.indexCount = g.level.leaves >= leafCount ? d.indexCount : g.level.indexCount;
            part.firstInstance = next;
            for (uint32_t i = 0; i < g.instanceCount; ++i) {
                const uint32_t instance = groups.shadingOrder()[g.firstInstance + i];
                const float fade = fades ? (*fades)[instance] : 0.f;
                if (fade >= 1.f) continue;  // drawn as its impostor alone
                const InstanceRecord& r = packed_.instances[d.firstInstance + instance];
                // Grown leaves reach past the box by at most the growth: cull by the grown box's sphere.
                if (!inView(frustum, r, d.objectBounds)) {
                    glm::vec3 centre;
                    float radius = 0.f;
                    instanceSphere(r.rows, d.objectBounds.lo, d.objectBounds.hi, &centre, &radius);
                    if (!frustum.holds(centre, radius * g.level.leafGrowth)) continue;
                }
                values[next] = LodInstance{g.level.leafGrowth, fade};
                out[next++] = r;
            }
            part.instanceCount = next - part.firstInstance;
            instanced += part.instanceCount;
            if (part.instanceCount > 0) frameDraws_.push_back(part);
        }
    }
    drawnInstances_ = instanced;
}

void MainPass::record(VkCommandBuffer cmd, const SceneDrawing& scene) const {
    beginRendering(cmd);
    scene.resources.bindGeometry(cmd);
    const VkDeviceSize zero = 0;
    if (plan_.lod) vkCmdBindVertexBuffers(cmd, kBindingLeafCentre, 1, &leafCentres_.buffer, &zero);
    // Under LOD every draw's records are this frame's (prepareLod); without, the scene's, and the
    // growth and fade one zero record read at stride 0.
    const VkBuffer instances = plan_.lod ? lodInstances_.buffer : scene.resources.instanceBuffer();
    vkCmdBindVertexBuffers(cmd, kBindingInstance, 1, &instances, &zero);
    vkCmdBindVertexBuffers(cmd, kBindingLodInstance, 1, &lodValues_.buffer, &zero);
    const VkPipelineLayout layout = scene.layouts.mainPass;
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, kSetFrame, 1, &frame_.frameSet, 0, nullptr);
    VkPipeline bound = VK_NULL_HANDLE;
    for (const Draw& d : plan_.lod ? frameDraws_ : scene.packed.draws) {
        const VkPipeline wanted = scene.pipelines.mainPassFor(d);
        if (wanted != bound) vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, bound = wanted);
        const VkDescriptorSet set = scene.resources.textureSet(d);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, kSetTexture, 1, &set, 0, nullptr);
        vkCmdPushConstants(cmd, layout, SceneLayouts::kPush.stageFlags, 0, sizeof d.push, &d.push);
        vkCmdDrawIndexed(cmd, d.indexCount, d.instanceCount, d.firstIndex, d.vertexOffset, d.firstInstance);
    }
    if (impostors_) impostors_->record(cmd);
    vkCmdEndRendering(cmd);
}

}  // namespace canopy::render
