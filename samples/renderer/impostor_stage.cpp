#include "impostor_stage.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <glm/gtc/packing.hpp>

#include "impostor_main_frag.h"
#include "impostor_main_vert.h"
#include "lod_stage.h"
#include "pipeline_builder.h"
#include "pipelines.h"

namespace canopy::render {

namespace {

// The band: leaves alone above 1.5 P, the impostor alone below P.
constexpr float kBandTop = 1.5f;
constexpr uint32_t kRecordVec4s = 4;  // rows 0..2, then (fade, 0, 0, 0)

float largestScale(const glm::mat4& m) {
    return std::max({glm::length(glm::vec3(m[0])), glm::length(glm::vec3(m[1])), glm::length(glm::vec3(m[2]))});
}

// Per view of the atlas: the rectangle of its cell the crown covers, (u0, v0, u1, v1) in the cell's
// [0, 1]^2 with v down (impostor_main.vert draws the quad over it alone: the bounding sphere's square
// holds empty texels, each a fragment the quad would shade only to discard); a view with nothing
// covered gets an empty rectangle.
std::vector<glm::vec4> coveredRects(const ImpostorAtlas& atlas) {
    const ImpostorLayout& l = atlas.layout;
    std::vector<glm::vec4> rects(l.views(), glm::vec4(0.f));
    for (uint32_t v = 0; v < l.views(); ++v) {
        glm::uvec2 lo(l.cell), hi(0);
        for (uint32_t y = 0; y < l.cell; ++y)
            for (uint32_t x = 0; x < l.cell; ++x) {
                const uint64_t t = uint64_t(v) * l.cell * l.cell + uint64_t(y) * l.cell + x;
                if (!(glm::unpackHalf2x16(atlas.words[6 * t + 1]).y > 0.5f)) continue;  // the fragment stage's coverage test
                lo = glm::min(lo, glm::uvec2(x, y)), hi = glm::max(hi, glm::uvec2(x + 1, y + 1));
            }
        if (hi.x > lo.x) rects[v] = glm::vec4(glm::vec2(lo), glm::vec2(hi)) / float(l.cell);
    }
    return rects;
}

}  // namespace

std::string impostorSettingsError(const RenderSettings& s) {
    if (!s.impostors) return {};
    if (!s.lod) return "impostors (the far tier) need level of detail on (--lod on)";
    if (s.lighting != Lighting::Canopy) return "impostors are lit with Canopy's terms: they need --lighting canopy";
    const std::vector<SceneLight> lights = createdLights(s);
    if (lights.size() != 1 || lights.front().kind != LightType::Directional)
        return "impostors are baked under one directional light; spot, point and several lights are not supported";
    if (s.temporalV) return "impostors keep no V history: temporal V and impostors do not go together";
    if (s.wind) return "impostors are baked at rest: wind and impostors do not go together";
    if (!std::isfinite(s.impostorPixels) || s.impostorPixels < 0.f)
        return "the impostor switch size must be a finite number of pixels >= 0";
    if (s.impostorCell < 4 || s.impostorCell > 256) return "the impostor cell must be 4..256 texels";
    if (s.impostorLightBuckets < 1 || s.impostorLightBuckets > 256) return "the impostor light buckets must be 1..256";
    return {};
}

float impostorFade(float radius, float distance, float tanHalfFovY, float viewportHeight, float switchPixels) {
    if (!(distance > radius) || !(switchPixels > 0.f)) return 0.f;
    const float diameterPixels = radius * viewportHeight / (distance * tanHalfFovY);
    return std::clamp((kBandTop * switchPixels - diameterPixels) / ((kBandTop - 1.f) * switchPixels), 0.f, 1.f);
}

ImpostorStage::ImpostorStage(host::VulkanHost& host, const scene::Scene& scene, const LodStage& lod, const PackedScene& packed,
                             const RenderSettings& settings, FeatureReport* report)
    : objects_(host), packed_(packed), settings_(settings) {
    ImpostorLayout layout;
    layout.cell = settings.impostorCell;
    layout.buckets = settings.impostorLightBuckets;
    size_t records = 0;
    for (const SceneLod::Asset& a : lod.scene().assets) {
        Asset asset;
        std::string error;
        // Before the bake: it stores the scattered sun beyond the leaf's own response with this T.
        for (const Draw& d : packed.draws)
            if (d.primitive == a.primitive) {
                asset.atlas.leafTransmitted = d.push.leaf.w;  // the paper's leaf (0 for the physical one)
                asset.atlas.leafTransmission = glm::vec3(d.push.leaf);  // the physical leaf's t x colour factor
            }
        if (!bakeImpostorAtlas(host, impostorAssetScene(scene, a.primitive), settings, layout, &asset.atlas, &error))
            throw std::runtime_error(error);
        // Its set's instances are the renderer's records, read in place (the scene's transforms may be
        // released by then: SceneRenderer::createReleasingTransforms): no copy of a forest's placements.
        asset.firstInstance = packed.setFirstInstance[a.set];
        asset.instances = setInstanceCount(packed, a.set);
        records += asset.instances;
        asset.words = objects_.buffer(asset.atlas.words.size() * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
        std::memcpy(asset.words.mapped, asset.atlas.words.data(), asset.atlas.words.size() * sizeof(uint32_t));
        report->resources.push_back({"renderer.impostor_atlas_" + std::to_string(assets_.size()), deviceBytes(objects_.device(), asset.words)});
        const std::vector<glm::vec4> rects = coveredRects(asset.atlas);
        asset.rects = objects_.buffer(rects.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
        std::memcpy(asset.rects.mapped, rects.data(), rects.size() * sizeof(glm::vec4));
        fades_.emplace_back(asset.instances, 0.f);
        trunkless_.emplace_back(asset.instances, uint8_t(0));
        assets_.push_back(std::move(asset));
    }
    records_ = objects_.buffer(std::max<size_t>(records, 1) * kRecordVec4s * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    report->resources.push_back({"renderer.impostor_instances", deviceBytes(objects_.device(), records_)});
    const uint32_t colorAttachments = 1 + (settings.aovs ? 2 + aovVisibilityAttachments(1) : 0);
    createPipeline(colorAttachments, true, &pipeline_, report);
    createPipeline(colorAttachments, false, &flatPipeline_, report);
    const VkDescriptorPool pool = objects_.descriptorPool(uint32_t(std::max<size_t>(assets_.size(), 1)),
                                                          {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, uint32_t(3 * std::max<size_t>(assets_.size(), 1))}});
    const std::vector<VkDescriptorSet> sets = objects_.allocateSets(pool, std::vector<VkDescriptorSetLayout>(assets_.size(), setLayout_));
    for (size_t k = 0; k < assets_.size(); ++k) {
        assets_[k].set = sets[k];
        const VkDescriptorBufferInfo words{assets_[k].words.buffer, 0, VK_WHOLE_SIZE}, instances{records_.buffer, 0, VK_WHOLE_SIZE};
        const VkDescriptorBufferInfo rects{assets_[k].rects.buffer, 0, VK_WHOLE_SIZE};
        const VkWriteDescriptorSet writes[3] = {
            {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = sets[k], .dstBinding = 0, .descriptorCount = 1,
             .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, .pBufferInfo = &words},
            {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = sets[k], .dstBinding = 1, .descriptorCount = 1,
             .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, .pBufferInfo = &instances},
            {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = sets[k], .dstBinding = 2, .descriptorCount = 1,
             .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, .pBufferInfo = &rects}};
        vkUpdateDescriptorSets(objects_.device(), 3, writes, 0, nullptr);
    }
}

void ImpostorStage::createPipeline(uint32_t colorAttachments, bool texelDepth, VkPipeline* out, FeatureReport* report) {
    const VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    if (!setLayout_) {
        setLayout_ = objects_.setLayout({{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                                         {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, stages, nullptr},
                                         {2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}});
        layout_ = objects_.pipelineLayout({setLayout_}, {stages, 0, uint32_t(sizeof(Push))});
    }
    const ImpostorLayout& l = assets_.empty() ? ImpostorLayout{} : assets_.front().atlas.layout;
    constexpr uint32_t kConstants = 9;
    const int32_t constants[kConstants] = {int32_t(l.azimuths), int32_t(l.elevations), int32_t(l.cell), int32_t(l.buckets),
                                           int32_t(settings_.terms), settings_.aovs ? 1 : 0, int32_t(aovVisibilityAttachments(1)),
                                           settings_.leafModel == LeafModel::Physical ? 1 : 0, texelDepth ? 1 : 0};
    static const char* const kNames[kConstants] = {"azimuths", "elevations", "cell", "buckets", "terms", "aovs",
                                                   "aov_visibility_attachments", "leaf_model", "texel_depth"};
    VkSpecializationMapEntry entries[kConstants];
    PipelineUse use{texelDepth ? "renderer.impostors" : "renderer.impostors_quad_depth", {}};
    for (uint32_t i = 0; i < kConstants; ++i) {
        entries[i] = {i, uint32_t(i * sizeof(int32_t)), sizeof(int32_t)};
        use.specConstants.push_back({kNames[i], constants[i]});
    }
    report->pipelines.push_back(use);
    const VkSpecializationInfo specialization{kConstants, entries, sizeof constants, constants};
    host::GraphicsPipelineDesc desc;
    desc.layout = layout_;
    desc.vertexShader = objects_.shader(impostor_main_vert, sizeof impostor_main_vert);
    desc.fragmentShader = objects_.shader(impostor_main_frag, sizeof impostor_main_frag);
    desc.specialization = &specialization;
    desc.colorFormats.assign(colorAttachments, kColorFormat);
    desc.depthFormat = kDepthFormat;
    check(host::createGraphicsPipeline(objects_.device(), desc, out), "vkCreateGraphicsPipelines (impostors)");
    objects_.adopt(*out);
}

void ImpostorStage::build(const Camera& camera, const glm::vec3& toLight, const glm::vec3& lightColor) {
    const float tanHalf = std::tan(glm::radians(camera.fovYDegrees) * 0.5f);
    const float aspect = float(settings_.width) / float(settings_.height);
    push_.viewProj = cameraViewProj(camera, aspect, packed_.all.lo, packed_.all.hi);
    push_.cameraPosition = glm::vec4(camera.position, 0.f);
    const ViewFrustum frustum = viewFrustum(push_.viewProj);
    // Per asset: the instances drawn (fade > 0, in view), with their distance; the impostors alone after the band's.
    std::vector<std::vector<std::pair<float, uint32_t>>> drawn(assets_.size());
    float nearest = INFINITY, farthest = 0.f;  // of the impostors alone
    for (size_t a = 0; a < assets_.size(); ++a) {
        Asset& asset = assets_[a];
        asset.texelDepth = 0;
        for (size_t i = 0; i < asset.instances; ++i) {
            const glm::mat4 m = recordTransform(packed_.instances[asset.firstInstance + i]);
            const glm::vec3 centre = glm::vec3(m * glm::vec4(asset.atlas.center, 1.f));
            const float radius = asset.atlas.radius * largestScale(m), distance = glm::distance(centre, camera.position);
            const float fade = impostorFade(radius, distance, tanHalf, float(settings_.height), settings_.impostorPixels);
            fades_[a][i] = fade;
            trunkless_[a][i] = fade >= 1.f && impostorFade(radius, distance, tanHalf, float(settings_.height), kTrunklessPixels) >= 1.f;
            if (!(fade > 0.f) || !frustum.holds(centre, radius)) continue;
            const bool alone = fade >= 1.f;
            drawn[a].push_back({alone ? distance : -1.f, uint32_t(i)});
            if (alone) nearest = std::min(nearest, distance), farthest = std::max(farthest, distance);
            else ++asset.texelDepth;
        }
        std::sort(drawn[a].begin(), drawn[a].end());  // the blend band's (-1) first, then front to back
    }
    // Depth band b of the impostors alone: distances up to nearest (farthest / nearest)^((b + 1) / kDepthBands).
    const float ratio = farthest > nearest ? farthest / nearest : 1.f;
    float bandLimit[kDepthBands];
    for (uint32_t b = 0; b < kDepthBands; ++b) bandLimit[b] = nearest * std::pow(ratio, float(b + 1) / float(kDepthBands));
    auto* out = static_cast<glm::vec4*>(records_.mapped);
    uint32_t next = 0;
    for (size_t a = 0; a < assets_.size(); ++a) {
        Asset& asset = assets_[a];
        asset.firstRecord = next;
        uint32_t band = 0;
        for (size_t k = 0; k < drawn[a].size(); ++k) {
            const auto [distance, i] = drawn[a][k];
            while (k >= asset.texelDepth && band + 1 < kDepthBands && distance > bandLimit[band])
                asset.bandEnd[band++] = next - asset.firstRecord;
            const InstanceRecord& record = packed_.instances[asset.firstInstance + i];  // the affine transform's rows
            for (uint32_t r = 0; r < 3; ++r) out[kRecordVec4s * next + r] = record.rows[r];
            out[kRecordVec4s * next + 3] = glm::vec4(fades_[a][i], 0.f, 0.f, 0.f);
            ++next;
        }
        asset.drawn = next - asset.firstRecord;
        while (band < kDepthBands) asset.bandEnd[band++] = asset.drawn;
    }
    push_.toLight = glm::vec4(glm::normalize(toLight), 0.f);
    push_.lightColor = glm::vec4(lightColor, 0.f);
}

void ImpostorStage::bindAsset(VkCommandBuffer cmd, const Asset& asset) const {
    Push push = push_;
    push.toLight.w = asset.atlas.leafTransmitted;
    if (settings_.leafModel == LeafModel::Physical) {
        // The push block is full (128 bytes, the guaranteed minimum): T's three channels as halves in
        // the bits of two unused floats (impostor_interface.glsl).
        const glm::vec3 t = asset.atlas.leafTransmission;
        push.toLight.w = glm::uintBitsToFloat(glm::packHalf2x16(glm::vec2(t.r, t.g)));
        push.cameraPosition.w = glm::uintBitsToFloat(glm::packHalf2x16(glm::vec2(t.b, 0.f)));
    }
    push.lightColor.w = asset.atlas.lightAzimuth;
    push.asset = glm::vec4(asset.atlas.center, asset.atlas.radius);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &asset.set, 0, nullptr);
    vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
}

void ImpostorStage::record(VkCommandBuffer cmd) const {
    if (drawnImpostors() == 0) return;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
    for (const Asset& asset : assets_) {
        if (asset.texelDepth == 0) continue;
        bindAsset(cmd, asset);
        vkCmdDraw(cmd, 6, asset.texelDepth, 0, asset.firstRecord);
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, flatPipeline_);
    for (uint32_t b = 0; b < kDepthBands; ++b)
        for (const Asset& asset : assets_) {
            const uint32_t first = b == 0 ? asset.texelDepth : asset.bandEnd[b - 1];
            if (asset.bandEnd[b] <= first) continue;
            bindAsset(cmd, asset);
            vkCmdDraw(cmd, 6, asset.bandEnd[b] - first, 0, asset.firstRecord + first);
        }
}

uint64_t ImpostorStage::drawnImpostors() const {
    uint64_t sum = 0;
    for (const Asset& a : assets_) sum += a.drawn;
    return sum;
}

}  // namespace canopy::render
