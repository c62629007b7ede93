// One host-side graphics pipeline builder for dynamic rendering, shared by the sample renderer and
// the host-side passes of the benchmarks (ctest/bench). A description names only what differs
// between their pipelines; the rest is fixed: triangle lists, filled, no culling (leaves are
// two-sided and glTF winding is not trusted), one sample, dynamic viewport and scissor, depth test
// and write on whenever there is a depth attachment.
#pragma once

#include <volk.h>

#include <cstdint>
#include <vector>

namespace canopy::host {

struct GraphicsPipelineDesc {
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkShaderModule vertexShader = VK_NULL_HANDLE;
    VkShaderModule fragmentShader = VK_NULL_HANDLE;       // null: no fragment stage (depth only)
    const VkSpecializationInfo* specialization = nullptr;  // the same constants for both stages
    uint32_t vertexStride = 0;                             // one interleaved binding, per vertex
    // Further bindings after binding 0 (e.g. a per-instance stream at binding 1); empty = none.
    std::vector<VkVertexInputBindingDescription> extraBindings;
    std::vector<VkVertexInputAttributeDescription> attributes;
    std::vector<VkFormat> colorFormats;
    // One per colour format; empty = no blending, every channel written.
    std::vector<VkPipelineColorBlendAttachmentState> blends;
    VkFormat depthFormat = VK_FORMAT_UNDEFINED;
    VkCompareOp depthCompare = VK_COMPARE_OP_LESS;
    float depthBiasSlope = 0.f;  // > 0: slope-scaled depth bias (shadow maps)
};

// vkCreateGraphicsPipelines for `desc`; returns its VkResult (out is null on failure).
VkResult createGraphicsPipeline(VkDevice device, const GraphicsPipelineDesc& desc, VkPipeline* out);

// A blend state that writes every channel without blending.
VkPipelineColorBlendAttachmentState writeAllChannels();

}  // namespace canopy::host
