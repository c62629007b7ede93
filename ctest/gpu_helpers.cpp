#include "gpu_helpers.h"

#include <canopy/canopy_layouts.h>
#include <glm/gtc/packing.hpp>

#include <cmath>

#include <cstring>
#include <iterator>

#include "cascade_eval_comp.h"
#include "lighting_eval_comp.h"

namespace canopy::test {

VkResult createSetAndLayout(VkDevice device, const std::vector<VkDescriptorSetLayoutBinding>& bindings,
                            VkShaderStageFlags pushStages, uint32_t pushBytes, SetAndLayout* out) {
    *out = {};
    const VkDescriptorSetLayoutCreateInfo sli{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO,
                                              .bindingCount = uint32_t(bindings.size()), .pBindings = bindings.data()};
    VkResult vr = vkCreateDescriptorSetLayout(device, &sli, nullptr, &out->setLayout);
    if (vr != VK_SUCCESS) return vr;
    std::vector<VkDescriptorPoolSize> sizes;
    for (const VkDescriptorSetLayoutBinding& b : bindings) sizes.push_back({b.descriptorType, b.descriptorCount});
    const VkDescriptorPoolCreateInfo pi{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO, .maxSets = 1,
                                        .poolSizeCount = uint32_t(sizes.size()), .pPoolSizes = sizes.data()};
    vr = vkCreateDescriptorPool(device, &pi, nullptr, &out->pool);
    if (vr != VK_SUCCESS) return vr;
    const VkDescriptorSetAllocateInfo ai{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO, .descriptorPool = out->pool,
                                         .descriptorSetCount = 1, .pSetLayouts = &out->setLayout};
    vr = vkAllocateDescriptorSets(device, &ai, &out->set);
    if (vr != VK_SUCCESS) return vr;
    const VkPushConstantRange push{pushStages, 0, pushBytes};
    const VkPipelineLayoutCreateInfo li{.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO, .setLayoutCount = 1,
                                        .pSetLayouts = &out->setLayout, .pushConstantRangeCount = pushBytes > 0 ? 1u : 0u,
                                        .pPushConstantRanges = &push};
    return vkCreatePipelineLayout(device, &li, nullptr, &out->layout);
}

void destroy(VkDevice device, SetAndLayout& s) {
    vkDestroyPipelineLayout(device, s.layout, nullptr);
    vkDestroyDescriptorPool(device, s.pool, nullptr);
    vkDestroyDescriptorSetLayout(device, s.setLayout, nullptr);
    s = {};
}

ComputeKernel::ComputeKernel(host::VulkanHost& host, const uint32_t* spirv, size_t spirvBytes, uint32_t storageBuffers,
                             bool sampledImage, uint32_t pushBytes, uint32_t sampledImageCount)
    : host_(host), storageBuffers_(storageBuffers), sampledImages_(sampledImage ? sampledImageCount : 0u) {
    const VkDevice device = host.device();
    std::vector<VkDescriptorSetLayoutBinding> bindings;
    for (uint32_t b = 0; b < storageBuffers; ++b)
        bindings.push_back({b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
    for (uint32_t i = 0; i < sampledImages_; ++i)
        bindings.push_back({storageBuffers + i, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
    createSetAndLayout(device, bindings, VK_SHADER_STAGE_COMPUTE_BIT, pushBytes, &set_);

    VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = spirvBytes;
    mi.pCode = spirv;
    VkShaderModule module = VK_NULL_HANDLE;
    vkCreateShaderModule(device, &mi, nullptr, &module);
    VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    ci.stage.module = module;
    ci.stage.pName = "main";
    ci.layout = set_.layout;
    vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline_);
    vkDestroyShaderModule(device, module, nullptr);
}

ComputeKernel::~ComputeKernel() {
    const VkDevice device = host_.device();
    vkDestroyPipeline(device, pipeline_, nullptr);
    destroy(device, set_);
}

void ComputeKernel::bind(std::initializer_list<VkBuffer> buffers, const VkDescriptorImageInfo* images) {
    std::vector<VkDescriptorBufferInfo> infos;
    for (VkBuffer b : buffers) infos.push_back({b, 0, VK_WHOLE_SIZE});
    std::vector<VkWriteDescriptorSet> writes;
    for (uint32_t k = 0; k < infos.size() && k < storageBuffers_; ++k) {
        VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        w.dstSet = set_.set;
        w.dstBinding = k;
        w.descriptorCount = 1;
        w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        w.pBufferInfo = &infos[k];
        writes.push_back(w);
    }
    for (uint32_t i = 0; images && i < sampledImages_; ++i) {
        VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        w.dstSet = set_.set;
        w.dstBinding = storageBuffers_ + i;
        w.descriptorCount = 1;
        w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
        w.pImageInfo = images + i;
        writes.push_back(w);
    }
    vkUpdateDescriptorSets(host_.device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
}

void ComputeKernel::record(VkCommandBuffer cmd, const void* push, uint32_t pushBytes, uint32_t invocations) const {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, set_.layout, 0, 1, &set_.set, 0, nullptr);
    if (pushBytes > 0) vkCmdPushConstants(cmd, set_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes, push);
    vkCmdDispatch(cmd, (invocations + 63) / 64, 1, 1);
    host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                        VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
}

VkResult uploadImage(host::VulkanHost& host, VkImage image, VkExtent2D extent, const void* data, size_t bytes,
                     VkPipelineStageFlags2 consumerStage, VkImageAspectFlags aspect) {
    host::HostBuffer staging = host.createBuffer(bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    std::memcpy(staging.mapped, data, bytes);
    const VkResult result = host.submitAndWait([&](VkCommandBuffer cmd) {
        host::imageBarrier(cmd, image, aspect, VK_IMAGE_LAYOUT_UNDEFINED,
                           VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
        VkBufferImageCopy region{};
        region.imageSubresource = {aspect, 0, 0, 1};
        region.imageExtent = {extent.width, extent.height, 1};
        vkCmdCopyBufferToImage(cmd, staging.buffer, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
        host::imageBarrier(cmd, image, aspect, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                           VK_ACCESS_2_TRANSFER_WRITE_BIT, consumerStage, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    });
    host.destroy(staging);
    return result;
}

EncodedMap encodedMapOf(const LightMapInfo& info) {
    return {info.image, info.format, info.encoding, info.countScale, info.countImage, info.countFormat, info.extent, info.layout};
}

EncodedMap encodedMapOf(const LightCascadesInfo& info) {
    return {info.image, info.format, info.encoding, info.countScale, info.countImage, info.countFormat, info.extent, info.layout};
}

std::vector<uint8_t> readStencilLayer(host::VulkanHost& host, const EncodedMap& map, uint32_t layer) {
    if (map.countImage == VK_NULL_HANDLE) return {};
    return host.readImage(map.countImage, map.countFormat, map.extent, map.layout, layer);
}

std::vector<uint8_t> readLightMapStencil(host::VulkanHost& host, const LightMapInfo& info) {
    return readStencilLayer(host, encodedMapOf(info), 0);
}

std::vector<float> readEncodedLayer(host::VulkanHost& host, const EncodedMap& map, uint32_t layer) {
    const std::vector<uint8_t> bytes = host.readImage(map.image, map.format, map.extent, map.layout, layer);
    const size_t texelCount = size_t(map.extent.width) * map.extent.height;
    std::vector<float> texels(4 * texelCount, 1.f);
    switch (map.encoding) {
        case LightMapEncoding::Rgba32f: std::memcpy(texels.data(), bytes.data(), bytes.size()); break;
        case LightMapEncoding::Rgba16f:
        case LightMapEncoding::Rgba16Unorm: {
            std::vector<uint16_t> halves(4 * texelCount);
            std::memcpy(halves.data(), bytes.data(), bytes.size());
            for (size_t i = 0; i < halves.size(); ++i)
                texels[i] = map.encoding == LightMapEncoding::Rgba16f ? glm::unpackHalf1x16(halves[i])
                                                                      : float(double(halves[i]) / 65535.0);
            if (map.encoding == LightMapEncoding::Rgba16Unorm)
                for (size_t t = 0; t < texelCount; ++t) texels[4 * t + 3] = float(double(halves[4 * t + 3]) / 65535.0 * map.countScale);
            break;
        }
        case LightMapEncoding::Rg32fStencil:
        case LightMapEncoding::Rg16UnormStencil: {
            const std::vector<uint8_t> counts = readStencilLayer(host, map, layer);
            for (size_t t = 0; t < texelCount; ++t) {
                if (map.encoding == LightMapEncoding::Rg32fStencil) {
                    std::memcpy(&texels[4 * t], bytes.data() + 8 * t, 8);
                } else {
                    uint16_t rg[2];
                    std::memcpy(rg, bytes.data() + 4 * t, 4);
                    texels[4 * t] = float(double(rg[0]) / 65535.0);
                    texels[4 * t + 1] = float(double(rg[1]) / 65535.0);
                }
                texels[4 * t + 3] = float(counts[t]) * map.countScale;
            }
            break;
        }
    }
    return texels;
}

std::vector<float> readLightMap(host::VulkanHost& host, const LightMapInfo& info) {
    return readEncodedLayer(host, encodedMapOf(info), 0);
}

EvalCase sampleCase(EvalOp op, float zn, float zf, float count, float zx, float alpha, bool inside) {
    EvalCase e;
    e.a = {zn, zf, count, zx};
    e.b.x = alpha;
    e.op = {op, inside ? 1u : 0u, 0u, 0u};
    return e;
}

EvalCase steppedCase(EvalOp op, float zn, float zf, float count, float zLeaf, float tolerance, float alphaOrOpacity,
                     bool inside) {
    EvalCase e;
    e.a = {zn, zf, count, zLeaf};
    e.b = {zLeaf, tolerance, alphaOrOpacity, 0.f};
    e.op = {op, inside ? 1u : 0u, 0u, 0u};
    return e;
}

EvalCase argsCase(EvalOp op, float x, float y, float z) {
    EvalCase e;
    e.a = {x, y, z, 0.f};
    e.op.x = op;
    return e;
}

EvalCase eq6Case(float light, glm::vec3 normal, glm::vec3 toLight, float thickness, float outDistance) {
    EvalCase e = argsCase(kEq6, light, thickness, outDistance);
    e.b = glm::vec4(normal, 0.f);
    e.c = glm::vec4(toLight, 0.f);
    return e;
}

namespace {
// Push constants of lighting_eval.comp.
struct EvalPush {
    glm::mat4 worldToLight;
    glm::uvec4 count;
};
static_assert(sizeof(EvalPush) == 80);
}  // namespace

ShadingEvaluator::ShadingEvaluator(host::VulkanHost& host)
    : host_(host),
      kernel_(host, lighting_eval_comp, sizeof lighting_eval_comp, /*storageBuffers=*/2, /*sampledImage=*/true,
              sizeof(EvalPush), /*sampledImageCount=*/6) {
    // Texel (x, y): Zn = 0.1 + 0.01 x, Zf = 0.6 + 0.02 y, count = x + 4 y; texel (3, 3) empty.
    mapTexels.resize(kMapSize * kMapSize * 4);
    for (uint32_t y = 0; y < kMapSize; ++y)
        for (uint32_t x = 0; x < kMapSize; ++x) {
            float* t = &mapTexels[4 * (y * kMapSize + x)];
            if (x == 3 && y == 3) {
                t[0] = 1.f, t[1] = 1.f, t[2] = 1.f, t[3] = 0.f;
            } else {
                const float zn = 0.1f + 0.01f * float(x), zf = 0.6f + 0.02f * float(y);
                t[0] = zn, t[1] = 1.f - zf, t[2] = zn, t[3] = float(x + 4 * y);
            }
        }
    // World x in [0, 8) spans the 4 texels (2 units each), world y in [0, 4) (1 unit each),
    // light depth z = 0.25 * world z + 0.5.
    worldToLight = glm::mat4(1.f);
    worldToLight[0][0] = 2.f / 8.f;
    worldToLight[1][1] = 2.f / 4.f;
    worldToLight[2][2] = 0.25f;
    worldToLight[3] = glm::vec4(-1.f, -1.f, 0.5f, 1.f);

    const VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    const VkExtent2D extent{kMapSize, kMapSize};
    image_ = host.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, extent, usage, VK_IMAGE_ASPECT_COLOR_BIT);
    uploadImage(host, image_.image, extent, mapTexels.data(), mapTexels.size() * 4, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);

    // The same texels in the other encodings (LightMapEncoding): half floats, 16-bit UNORM with the
    // count / 255, and RG32F with the count in an S8_UINT stencil image.
    const size_t texelCount = size_t(kMapSize) * kMapSize;
    std::vector<uint16_t> halves(4 * texelCount), unorms(4 * texelCount), rg16(2 * texelCount);
    std::vector<float> rg(2 * texelCount);
    std::vector<uint8_t> stencil(texelCount);
    for (size_t t = 0; t < texelCount; ++t) {
        const float* m = &mapTexels[4 * t];
        for (int c = 0; c < 4; ++c) {
            halves[4 * t + c] = uint16_t(glm::packHalf1x16(m[c]));
            const double unit = c == 3 ? double(m[c]) / double(layout::kLightMapUnormCountRange) : double(m[c]);
            unorms[4 * t + c] = uint16_t(std::lround(unit * 65535.0));
        }
        rg[2 * t] = m[0];
        rg[2 * t + 1] = m[1];
        rg16[2 * t] = unorms[4 * t];
        rg16[2 * t + 1] = unorms[4 * t + 1];
        stencil[t] = uint8_t(m[3]);
    }
    auto make = [&](VkFormat format, VkImageAspectFlags aspect, const void* data, size_t bytes) {
        host::HostImage image = host.createImage(format, extent, usage, aspect);
        uploadImage(host, image.image, extent, data, bytes, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, aspect);
        return image;
    };
    encoded_[0] = make(VK_FORMAT_R16G16B16A16_SFLOAT, VK_IMAGE_ASPECT_COLOR_BIT, halves.data(), halves.size() * 2);
    encoded_[1] = make(VK_FORMAT_R16G16B16A16_UNORM, VK_IMAGE_ASPECT_COLOR_BIT, unorms.data(), unorms.size() * 2);
    encoded_[2] = make(VK_FORMAT_R32G32_SFLOAT, VK_IMAGE_ASPECT_COLOR_BIT, rg.data(), rg.size() * 4);
    encoded_[3] = make(VK_FORMAT_S8_UINT, VK_IMAGE_ASPECT_STENCIL_BIT, stencil.data(), stencil.size());
    encoded_[4] = make(VK_FORMAT_R16G16_UNORM, VK_IMAGE_ASPECT_COLOR_BIT, rg16.data(), rg16.size() * 2);
    halfTexels.resize(4 * texelCount);
    unormTexels.resize(4 * texelCount);
    for (size_t i = 0; i < halfTexels.size(); ++i) {
        halfTexels[i] = glm::unpackHalf1x16(halves[i]);
        unormTexels[i] = float(double(unorms[i]) / 65535.0);
    }

    VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    si.magFilter = si.minFilter = VK_FILTER_NEAREST;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    vkCreateSampler(host.device(), &si, nullptr, &sampler_);
}

ShadingEvaluator::~ShadingEvaluator() {
    vkDestroySampler(host_.device(), sampler_, nullptr);
    host_.destroy(image_);
    for (host::HostImage& image : encoded_) host_.destroy(image);
}

std::vector<glm::vec4> ShadingEvaluator::run(const std::vector<EvalCase>& cases) {
    const VkDeviceSize inBytes = cases.size() * sizeof(EvalCase);
    const VkDeviceSize outBytes = cases.size() * 2 * sizeof(glm::vec4);
    host::HostBuffer in = host_.createBuffer(inBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    host::HostBuffer out = host_.createBuffer(outBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memcpy(in.mapped, cases.data(), inBytes);
    const VkImageLayout read = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    const VkDescriptorImageInfo maps[6] = {{sampler_, image_.view, read},      {sampler_, encoded_[0].view, read},
                                           {sampler_, encoded_[1].view, read}, {sampler_, encoded_[2].view, read},
                                           {sampler_, encoded_[3].view, read}, {sampler_, encoded_[4].view, read}};
    kernel_.bind({in.buffer, out.buffer}, maps);
    const EvalPush push{worldToLight, glm::uvec4(uint32_t(cases.size()), 0, 0, 0)};
    host_.submitAndWait([&](VkCommandBuffer cmd) { kernel_.record(cmd, &push, sizeof push, uint32_t(cases.size())); });
    std::vector<glm::vec4> results(cases.size() * 2);
    std::memcpy(results.data(), out.mapped, outBytes);
    host_.destroy(in);
    host_.destroy(out);
    return results;
}

std::vector<glm::vec4> evaluateCascades(host::VulkanHost& host, const LightCascadesInfo& info, const std::vector<glm::vec4>& points) {
    if (points.empty()) return {};
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    host::HostBuffer pointBuffer = host.createBuffer(points.size() * 16, storage, true);
    host::HostBuffer block = host.createBuffer(sizeof info.shading, storage, true);
    host::HostBuffer results = host.createBuffer(points.size() * 16, storage, true);
    std::memcpy(pointBuffer.mapped, points.data(), points.size() * 16);
    std::memcpy(block.mapped, &info.shading, sizeof info.shading);
    VkResult vr = VK_ERROR_UNKNOWN;
    {
        ComputeKernel kernel(host, cascade_eval_comp, sizeof cascade_eval_comp, 3, true, 32);
        const VkDescriptorImageInfo image{info.sampler, info.arrayView, info.layout};
        kernel.bind({pointBuffer.buffer, block.buffer, results.buffer}, &image);
        const glm::uvec4 push[2] = {glm::uvec4(uint32_t(points.size()), 0, 0, 0), glm::uvec4(0)};  // mode 0: transmittance
        vr = host.submitAndWait([&](VkCommandBuffer cmd) { kernel.record(cmd, &push, sizeof push, uint32_t(points.size())); });
    }
    std::vector<glm::vec4> out;
    if (vr == VK_SUCCESS) {
        out.resize(points.size());
        std::memcpy(out.data(), results.mapped, points.size() * 16);
    }
    for (host::HostBuffer* b : {&pointBuffer, &block, &results}) host.destroy(*b);
    return out;
}

}  // namespace canopy::test
