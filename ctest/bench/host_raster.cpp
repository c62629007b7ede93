#include "host_raster.h"

#include <glm/gtc/type_ptr.hpp>

#include <cstdio>
#include <cstring>

#include "bench_colour_frag.h"
#include "bench_depth_frag.h"
#include "bench_position_vert.h"
#include "bench_raster_vert.h"
#include "pipeline_builder.h"

namespace canopy::bench {

const RasterConfig kDepthPass{"depth_pass", VK_FORMAT_UNDEFINED, false, VK_FORMAT_D32_SFLOAT, VK_COMPARE_OP_LESS,
                              /*positionOnly*/ true, /*colourShader*/ false};

HostPasses::HostPasses(host::VulkanHost& h, const Foliage& foliage, bool masks) : host_(h), masks_(masks) {
    const std::vector<PackedVertex> vertices = packVertices(foliage.geometry);
    vertexBuffer_ = h.createBuffer(vertices.size() * sizeof vertices[0], VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    std::memcpy(vertexBuffer_.mapped, vertices.data(), vertices.size() * sizeof vertices[0]);
    const auto& indices = foliage.geometry.indices;
    indexBuffer_ = h.createBuffer(indices.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, true);
    std::memcpy(indexBuffer_.mapped, indices.data(), indices.size() * 4);
    indexCount_ = uint32_t(indices.size());
    createMaskArray(foliage.geometry);
    createLayout();
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 2;
    vkCreateQueryPool(h.device(), &qi, nullptr, &timestamps_);
    qi.queryType = VK_QUERY_TYPE_OCCLUSION;
    qi.queryCount = 1;
    vkCreateQueryPool(h.device(), &qi, nullptr, &occlusion_);
}
HostPasses::~HostPasses() {
    VkDevice d = host_.device();
    for (auto& [config, pipeline] : pipelines_) vkDestroyPipeline(d, pipeline, nullptr);
    destroyTargets();
    vkDestroyQueryPool(d, timestamps_, nullptr);
    vkDestroyQueryPool(d, occlusion_, nullptr);
    test::destroy(d, set_);
    vkDestroySampler(d, maskSampler_, nullptr);
    vkDestroyImageView(d, maskArrayView_, nullptr);
    host_.destroy(maskImage_);
    host_.destroy(vertexBuffer_);
    host_.destroy(indexBuffer_);
}

void HostPasses::setMapSize(uint32_t size) {
    destroyTargets();
    size_ = size;
}

double HostPasses::run(const RasterConfig& config, const float worldToLight[16], float opacity, uint64_t* fragments) {
    return runLayers(config, {worldToLight}, opacity, fragments);
}

double HostPasses::runLayers(const RasterConfig& config, const std::vector<const float*>& worldToLight, float opacity,
                             uint64_t* fragments) {
    const VkPipeline pipeline = pipelineFor(config);
    if (!pipeline) return -1.0;
    host::HostImage* colour = config.colour ? target(config.colour, VK_IMAGE_ASPECT_COLOR_BIT) : nullptr;
    host::HostImage* depth = config.depth ? target(config.depth, VK_IMAGE_ASPECT_DEPTH_BIT) : nullptr;
    host::HostImage* count = config.countFormat ? target(config.countFormat, VK_IMAGE_ASPECT_COLOR_BIT) : nullptr;
    const VkResult vr = host_.submitAndWait([&](VkCommandBuffer cmd) {
        vkCmdResetQueryPool(cmd, timestamps_, 0, 2);
        if (fragments) vkCmdResetQueryPool(cmd, occlusion_, 0, 1);
        // The contents are cleared: only the previous rendering's attachment writes must be done
        // (the previous submission's, and the previous layer's of this one).
        VkImageMemoryBarrier2 barriers[3]{};
        uint32_t barrierCount = 0;
        for (host::HostImage* c : {colour, count}) {
            if (!c) continue;
            VkImageMemoryBarrier2& b = barriers[barrierCount++];
            b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2;
            b.srcStageMask = b.dstStageMask = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
            b.srcAccessMask = VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
            b.dstAccessMask = VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
            b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
            b.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
            b.image = c->image;
            b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        }
        if (depth) {
            VkImageMemoryBarrier2& b = barriers[barrierCount++];
            b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2;
            b.srcStageMask = b.dstStageMask =
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
            b.srcAccessMask = VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
            b.dstAccessMask =
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
            b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
            b.newLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
            b.image = depth->image;
            b.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, 1};
        }
        VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
        dep.imageMemoryBarrierCount = barrierCount;
        dep.pImageMemoryBarriers = barriers;
        vkCmdPipelineBarrier2(cmd, &dep);
        vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps_, 0);
        if (fragments) vkCmdBeginQuery(cmd, occlusion_, 0, 0);
        for (size_t layer = 0; layer < worldToLight.size(); ++layer) {
            if (layer > 0) vkCmdPipelineBarrier2(cmd, &dep);
            recordRendering(cmd, pipeline, colour, depth, count, worldToLight[layer], opacity);
        }
        if (fragments) vkCmdEndQuery(cmd, occlusion_, 0);
        vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps_, 1);
    });
    if (vr != VK_SUCCESS) return -1.0;
    uint64_t stamps[2] = {};
    if (vkGetQueryPoolResults(host_.device(), timestamps_, 0, 2, sizeof stamps, stamps, 8, VK_QUERY_RESULT_64_BIT) !=
        VK_SUCCESS)
        return -1.0;
    if (fragments &&
        vkGetQueryPoolResults(host_.device(), occlusion_, 0, 1, 8, fragments, 8, VK_QUERY_RESULT_64_BIT) != VK_SUCCESS)
        return -1.0;
    return double(stamps[1] - stamps[0]) * double(host_.properties().limits.timestampPeriod);
}

void HostPasses::recordRendering(VkCommandBuffer cmd, VkPipeline pipeline, host::HostImage* colour, host::HostImage* depth,
                                 host::HostImage* count, const float worldToLight[16], float opacity) {
    const VkExtent2D extent{size_, size_};
    VkRenderingAttachmentInfo colourAttachments[2]{{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO},
                                                   {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO}};
    VkRenderingAttachmentInfo depthAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, extent};
    rendering.layerCount = 1;
    if (colour) {
        for (uint32_t a = 0; a < (count ? 2u : 1u); ++a) {
            colourAttachments[a].imageView = a == 0 ? colour->view : count->view;
            colourAttachments[a].imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
            colourAttachments[a].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
            colourAttachments[a].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
            colourAttachments[a].clearValue.color =
                a == 0 ? VkClearColorValue{{1.f, 1.f, 1.f, 0.f}} : VkClearColorValue{{0.f, 0.f, 0.f, 0.f}};
        }
        rendering.colorAttachmentCount = count ? 2u : 1u;
        rendering.pColorAttachments = colourAttachments;
    }
    if (depth) {
        depthAttachment.imageView = depth->view;
        depthAttachment.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depthAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depthAttachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        depthAttachment.clearValue.depthStencil = {1.f, 0};
        rendering.pDepthAttachment = &depthAttachment;
    }
    vkCmdBeginRendering(cmd, &rendering);
    const VkViewport viewport{0.f, 0.f, float(size_), float(size_), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, extent};
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, set_.layout, 0, 1, &set_.set, 0, nullptr);
    layout::LightPassPush push{};
    push.worldToLight = glm::make_mat4(worldToLight);
    push.maskCutoff = glm::vec4(0.5f, opacity, 0.f, 0.f);
    vkCmdPushConstants(cmd, set_.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
    const VkDeviceSize offset = 0;
    vkCmdBindVertexBuffers(cmd, 0, 1, &vertexBuffer_.buffer, &offset);
    vkCmdBindIndexBuffer(cmd, indexBuffer_.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, indexCount_, 1, 0, 0, 0);
    vkCmdEndRendering(cmd);
}

void HostPasses::createMaskArray(const scene::CanopyGeometry& g) {
    // The mask array (the foliage's masks, or a 1x1 opaque layer) behind a 2D-array view.
    const uint32_t w = masks_ ? g.maskWidth : 1, hgt = masks_ ? g.maskHeight : 1;
    maskImage_ = host_.createImage(VK_FORMAT_R8_UNORM, {w, hgt},
                                   VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                   VK_IMAGE_ASPECT_COLOR_BIT);
    std::vector<uint8_t> texels = masks_ ? std::vector<uint8_t>(g.maskAlpha.begin(), g.maskAlpha.begin() + size_t(w) * hgt)
                                         : std::vector<uint8_t>{255};
    test::uploadImage(host_, maskImage_.image, {w, hgt}, texels.data(), texels.size(),
                      VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT);
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = maskImage_.image;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
    vi.format = VK_FORMAT_R8_UNORM;
    vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCreateImageView(host_.device(), &vi, nullptr, &maskArrayView_);
    VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    si.magFilter = si.minFilter = VK_FILTER_LINEAR;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    vkCreateSampler(host_.device(), &si, nullptr, &maskSampler_);
}

void HostPasses::createLayout() {
    VkDevice d = host_.device();
    const std::vector<VkDescriptorSetLayoutBinding> bindings{
        {layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}};
    test::createSetAndLayout(d, bindings, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                             sizeof(layout::LightPassPush), &set_);
    const VkDescriptorImageInfo image{maskSampler_, maskArrayView_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const VkWriteDescriptorSet write{.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = set_.set,
                                     .dstBinding = layout::kBindingAlphaMasks, .descriptorCount = 1,
                                     .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &image};
    vkUpdateDescriptorSets(d, 1, &write, 0, nullptr);
}

VkShaderModule HostPasses::module(const uint32_t* code, size_t words) {
    VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = words * 4;
    mi.pCode = code;
    VkShaderModule m = VK_NULL_HANDLE;
    vkCreateShaderModule(host_.device(), &mi, nullptr, &m);
    return m;
}

VkPipeline HostPasses::pipelineFor(const RasterConfig& config) {
    for (auto& [c, p] : pipelines_)
        if (c == &config) return p;
    VkDevice d = host_.device();
    // With masks every pass reads texcoord and mask layer and alpha-tests; without, the depth
    // pass reads the position alone and has no fragment stage (the usual depth-only pass).
    const bool positionOnly = config.positionOnly && !masks_;
    const bool fragmentStage = config.colourShader || masks_;
    VkShaderModule vs = positionOnly ? module(bench_position_vert, std::size(bench_position_vert))
                                     : module(bench_raster_vert, std::size(bench_raster_vert));
    VkShaderModule fs = VK_NULL_HANDLE;
    if (fragmentStage)
        fs = config.colourShader ? module(bench_colour_frag, std::size(bench_colour_frag))
                                 : module(bench_depth_frag, std::size(bench_depth_frag));
    const VkBool32 useMask = masks_ ? VK_TRUE : VK_FALSE;
    const VkSpecializationMapEntry entry{layout::kSpecUseAlphaMask, 0, sizeof(VkBool32)};
    const VkSpecializationInfo spec{1, &entry, sizeof useMask, &useMask};
    host::GraphicsPipelineDesc desc;
    desc.layout = set_.layout;
    desc.vertexShader = vs;
    desc.fragmentShader = fs;
    desc.specialization = &spec;
    desc.vertexStride = layout::kVertexStride;
    desc.attributes = {{layout::kAttrPosition, 0, VK_FORMAT_R32G32B32_SFLOAT, layout::kOffsetPosition}};
    if (!positionOnly)
        desc.attributes.insert(desc.attributes.end(),
                               {{layout::kAttrTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, layout::kOffsetTexcoord},
                                {layout::kAttrMaskLayer, 0, VK_FORMAT_R32_UINT, layout::kOffsetMaskLayer},
                                {layout::kAttrOpacity, 0, VK_FORMAT_R32_SFLOAT, layout::kOffsetOpacity}});
    VkPipelineColorBlendAttachmentState blend{};
    blend.blendEnable = config.blend ? VK_TRUE : VK_FALSE;
    blend.srcColorBlendFactor = blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE;
    blend.colorBlendOp = VK_BLEND_OP_MIN;
    blend.srcAlphaBlendFactor = blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    blend.alphaBlendOp = VK_BLEND_OP_ADD;
    blend.colorWriteMask = config.writeMask ? config.writeMask
                           : config.colour == VK_FORMAT_R32_SFLOAT ? VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT)
                           : config.colour == VK_FORMAT_R32G32_SFLOAT
                               ? VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT)
                               : VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT |
                                                       VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT);
    if (config.colour) {
        desc.colorFormats.push_back(config.colour);
        desc.blends.push_back(blend);
    }
    if (config.colour && config.countFormat) {
        // The split-off count: R32F, blend ADD on R.
        VkPipelineColorBlendAttachmentState count = blend;
        count.colorBlendOp = VK_BLEND_OP_ADD;
        count.colorWriteMask = VK_COLOR_COMPONENT_R_BIT;
        desc.colorFormats.push_back(config.countFormat);
        desc.blends.push_back(count);
    }
    desc.depthFormat = config.depth;
    desc.depthCompare = config.depthCompare;
    VkPipeline pipeline = VK_NULL_HANDLE;
    const VkResult vr = host::createGraphicsPipeline(d, desc, &pipeline);
    vkDestroyShaderModule(d, vs, nullptr);
    if (fs) vkDestroyShaderModule(d, fs, nullptr);
    if (vr != VK_SUCCESS) {
        std::fprintf(stderr, "error: pipeline %s: VkResult %d\n", config.name, int(vr));
        return VK_NULL_HANDLE;
    }
    pipelines_.push_back({&config, pipeline});
    return pipeline;
}

host::HostImage* HostPasses::target(VkFormat format, VkImageAspectFlags aspect) {
    for (auto& [f, image] : targets_)
        if (f == format) return &image;
    const VkImageUsageFlags usage = aspect == VK_IMAGE_ASPECT_DEPTH_BIT ? VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
                                                                        : VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT;
    targets_.push_back({format, host_.createImage(format, {size_, size_}, usage, aspect)});
    return &targets_.back().second;
}
void HostPasses::destroyTargets() {
    for (auto& [f, image] : targets_) host_.destroy(image);
    targets_.clear();
}

void addSyntheticMask(scene::CanopyGeometry* g) {
    constexpr uint32_t kSize = 64;
    g->maskWidth = g->maskHeight = kSize;
    g->maskLayersCount = 1;
    g->maskCutoff = 0.5f;
    g->maskAlpha.assign(kSize * kSize, 0);
    for (uint32_t y = 0; y < kSize; ++y)
        for (uint32_t x = 0; x < kSize; ++x) {
            const double u = (x + 0.5) / kSize * 2 - 1, v = (y + 0.5) / kSize * 2 - 1;
            g->maskAlpha[y * kSize + x] = u * u + v * v * 1.6 <= 1.0 ? 255 : 0;
        }
    g->maskLayers.assign(g->leafIds.size(), 0u);
}

float meanOpacity(const scene::CanopyGeometry& g) {
    double sum = 0;
    for (float t : g.leafTransparency) sum += 1.0 - t;
    return g.leafTransparency.empty() ? 1.f : float(sum / double(g.leafTransparency.size()));
}

}  // namespace canopy::bench
