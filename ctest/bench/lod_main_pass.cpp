#include "lod_main_pass.h"

#include <canopy/canopy_layouts.h>

#include <cstring>

#include "lod_main_frag.h"
#include "lod_main_vert.h"
#include "pipeline_builder.h"

namespace canopy::bench {

namespace {

struct Vertex {
    float position[3], normal[3], leafCentre[3];
};

struct Push {
    glm::mat4 viewProj;
    glm::vec4 rows[3];
    glm::vec4 params;
};
static_assert(sizeof(Push) == 128);

struct Block {
    layout::CascadeShading cascades;
    glm::vec4 toLight;
};

// Per vertex: its position, its leaf's normal (of the leaf's first triangle) and its leaf's centre
// (the mean of the vertices carrying the leaf id, as Canopy computes it).
std::vector<Vertex> vertices(const scene::CanopyGeometry& g) {
    const size_t n = g.leafIds.size();
    std::vector<glm::dvec4> centre(size_t(g.leafCount) + 1, glm::dvec4(0.0));
    std::vector<glm::vec3> normal(size_t(g.leafCount) + 1, glm::vec3(0.f));
    auto p = [&](uint32_t v) { return glm::vec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]); };
    for (uint32_t v = 0; v < n; ++v) centre[g.leafIds[v]] += glm::dvec4(glm::dvec3(p(v)), 1.0);
    for (size_t t = 0; t + 2 < g.indices.size(); t += 3) {
        glm::vec3& leaf = normal[g.leafIds[g.indices[t]]];
        if (leaf != glm::vec3(0.f)) continue;
        const glm::vec3 c = glm::cross(p(g.indices[t + 1]) - p(g.indices[t]), p(g.indices[t + 2]) - p(g.indices[t]));
        leaf = glm::length(c) > 0.f ? glm::normalize(c) : glm::vec3(0.f, 1.f, 0.f);
    }
    std::vector<Vertex> out(n);
    for (uint32_t v = 0; v < n; ++v) {
        const glm::vec3 c = glm::vec3(glm::dvec3(centre[g.leafIds[v]]) / std::max(centre[g.leafIds[v]].w, 1.0));
        const glm::vec3 position = p(v), nrm = normal[g.leafIds[v]];
        std::memcpy(out[v].position, &position, 12);
        std::memcpy(out[v].normal, &nrm, 12);
        std::memcpy(out[v].leafCentre, &c, 12);
    }
    return out;
}

VkShaderModule shaderModule(VkDevice device, const uint32_t* code, size_t bytes) {
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = bytes;
    info.pCode = code;
    VkShaderModule module = VK_NULL_HANDLE;
    vkCreateShaderModule(device, &info, nullptr, &module);
    return module;
}

}  // namespace

LodMainPass::LodMainPass(host::VulkanHost& host, const scene::CanopyGeometry& geometry, VkExtent2D extent)
    : host_(host), extent_(extent) {
    const VkDevice device = host.device();
    if (!geometry.leafTransparency.empty()) transparency_ = geometry.leafTransparency.front();
    const std::vector<Vertex> packed = vertices(geometry);
    vertices_ = host.createBuffer(packed.size() * sizeof(Vertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    std::memcpy(vertices_.mapped, packed.data(), packed.size() * sizeof(Vertex));
    indices_ = host.createBuffer(geometry.indices.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, true);
    std::memcpy(indices_.mapped, geometry.indices.data(), geometry.indices.size() * 4);
    block_ = host.createBuffer(sizeof(Block), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);
    color_ = host.createImage(VK_FORMAT_R8G8B8A8_UNORM, extent, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                              VK_IMAGE_ASPECT_COLOR_BIT);
    depth_ = host.createImage(VK_FORMAT_D32_SFLOAT, extent, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);

    // Its result unchecked, as the buffer and image creations above: what failed stays null.
    test::createSetAndLayout(device,
                             {{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                              {1, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}},
                             VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, sizeof(Push), &sets_);

    host::GraphicsPipelineDesc desc;
    desc.layout = sets_.layout;
    desc.vertexShader = shaderModule(device, lod_main_vert, sizeof lod_main_vert);
    desc.fragmentShader = shaderModule(device, lod_main_frag, sizeof lod_main_frag);
    desc.vertexStride = sizeof(Vertex);
    desc.attributes = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0}, {1, 0, VK_FORMAT_R32G32B32_SFLOAT, 12}, {2, 0, VK_FORMAT_R32G32B32_SFLOAT, 24}};
    desc.colorFormats = {VK_FORMAT_R8G8B8A8_UNORM};
    desc.depthFormat = VK_FORMAT_D32_SFLOAT;
    if (host::createGraphicsPipeline(device, desc, &pipeline_) != VK_SUCCESS) pipeline_ = VK_NULL_HANDLE;
    vkDestroyShaderModule(device, desc.vertexShader, nullptr);
    vkDestroyShaderModule(device, desc.fragmentShader, nullptr);
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 2;
    vkCreateQueryPool(device, &qi, nullptr, &queries_);
}

LodMainPass::~LodMainPass() {
    const VkDevice device = host_.device();
    vkDestroyQueryPool(device, queries_, nullptr);
    vkDestroyPipeline(device, pipeline_, nullptr);
    test::destroy(device, sets_);
    for (host::HostImage* i : {&color_, &depth_}) host_.destroy(*i);
    for (host::HostBuffer* b : {&vertices_, &indices_, &block_}) host_.destroy(*b);
}

double LodMainPass::render(const glm::mat4& viewProj, const std::vector<MainDraw>& draws, const LightCascadesInfo& cascades,
                           const glm::vec3& lightDirection) {
    Block block{};
    std::memcpy(&block.cascades, &cascades.shading, sizeof block.cascades);
    block.toLight = glm::vec4(-glm::normalize(lightDirection), 0.f);
    std::memcpy(block_.mapped, &block, sizeof block);
    const VkDescriptorImageInfo image{cascades.sampler, cascades.arrayView, cascades.layout};
    const VkDescriptorBufferInfo buffer{block_.buffer, 0, sizeof(Block)};
    VkWriteDescriptorSet writes[2] = {{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}, {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}};
    writes[0].dstSet = writes[1].dstSet = sets_.set;
    writes[0].dstBinding = 0, writes[0].descriptorCount = 1, writes[0].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    writes[0].pImageInfo = &image;
    writes[1].dstBinding = 1, writes[1].descriptorCount = 1, writes[1].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    writes[1].pBufferInfo = &buffer;
    vkUpdateDescriptorSets(host_.device(), 2, writes, 0, nullptr);
    const VkResult vr = host_.submitAndWait([&](VkCommandBuffer cmd) {
        vkCmdResetQueryPool(cmd, queries_, 0, 2);
        host::imageBarrier(cmd, color_.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                           VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
        host::imageBarrier(cmd, depth_.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                           VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                           VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                           VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
        vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, 0);
        VkRenderingAttachmentInfo colorAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        colorAttachment.imageView = color_.view;
        colorAttachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        colorAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        colorAttachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        colorAttachment.clearValue.color = {{0.6f, 0.7f, 0.85f, 0.f}};
        VkRenderingAttachmentInfo depthAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        depthAttachment.imageView = depth_.view;
        depthAttachment.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depthAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depthAttachment.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        depthAttachment.clearValue.depthStencil = {1.f, 0};
        VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
        rendering.renderArea = {{0, 0}, extent_};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &colorAttachment;
        rendering.pDepthAttachment = &depthAttachment;
        vkCmdBeginRendering(cmd, &rendering);
        // Flipped viewport: row 0 is the top of the image with a conventional (y up) projection.
        const VkViewport viewport{0.f, float(extent_.height), float(extent_.width), -float(extent_.height), 0.f, 1.f};
        const VkRect2D scissor{{0, 0}, extent_};
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, sets_.layout, 0, 1, &sets_.set, 0, nullptr);
        const VkDeviceSize zero = 0;
        vkCmdBindVertexBuffers(cmd, 0, 1, &vertices_.buffer, &zero);
        vkCmdBindIndexBuffer(cmd, indices_.buffer, 0, VK_INDEX_TYPE_UINT32);
        for (const MainDraw& d : draws) {
            Push push{};
            push.viewProj = viewProj;
            std::memcpy(push.rows, d.transform, 48);
            push.params = glm::vec4(d.leafGrowth, transparency_, 0.f, 0.f);
            vkCmdPushConstants(cmd, sets_.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
            vkCmdDrawIndexed(cmd, d.indexCount, 1, 0, 0, 0);
        }
        vkCmdEndRendering(cmd);
        vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, 1);
        host::imageBarrier(cmd, color_.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                           VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
    });
    if (vr != VK_SUCCESS) return -1.0;
    uint64_t stamps[2] = {};
    if (vkGetQueryPoolResults(host_.device(), queries_, 0, 2, sizeof stamps, stamps, sizeof stamps[0],
                              VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS)
        return -1.0;
    return double(stamps[1] - stamps[0]) * double(host_.properties().limits.timestampPeriod) * 1e-6;
}

std::vector<uint8_t> LodMainPass::readColor() {
    return host_.readImage(color_.image, VK_FORMAT_R8G8B8A8_UNORM, extent_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
}

}  // namespace canopy::bench
