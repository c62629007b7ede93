#include "scene_resources.h"

#include <algorithm>
#include <cstring>

namespace canopy::render {

SceneResources::SceneResources(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed,
                               const FramePlan& plan, VkDescriptorSetLayout textureSetLayout, FeatureReport* report)
    : objects_(host) {
    createGeometry(scene, packed, plan.vertexStride, report);
    slots_.push_back({});
    for (int t : packed.usedTextures) slots_.push_back({t, false});
    for (int t : packed.usedNormalTextures) slots_.push_back({t, true});
    createTextures(scene, report);
    createTextureSets(packed, textureSetLayout);
    check(host.submitAndWait([&](VkCommandBuffer cmd) { recordUploads(cmd); }), "texture upload");
}

void SceneResources::createGeometry(const scene::Scene& scene, const PackedScene& packed, uint32_t stride, FeatureReport* report) {
    // Host-visible: written once here. Without baked ambient only the 32-byte prefix of each vertex is copied.
    vertices_ = objects_.buffer(packed.vertices.size() * stride, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    for (size_t v = 0; v < packed.vertices.size(); ++v)
        std::memcpy(static_cast<uint8_t*>(vertices_.mapped) + v * stride, &packed.vertices[v], stride);
    indices_ = objects_.buffer(packed.indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    std::memcpy(indices_.mapped, packed.indices.data(), packed.indices.size() * sizeof(uint32_t));
    const VkDevice device = objects_.device();
    report->resources.push_back({stride == kColoredVertexStride      ? "renderer.vertices (88 B: + baked ambient, tangent, normal-map uv, COLOR_0)"
                                 : stride == kNormalMappedVertexStride ? "renderer.vertices (80 B: + baked ambient, tangent, normal-map uv)"
                                 : stride == kBakedVertexStride     ? "renderer.vertices (56 B: + baked ambient)"
                                                                    : "renderer.vertices (32 B)",
                                 deviceBytes(device, vertices_)});
    report->resources.push_back({"renderer.indices", deviceBytes(device, indices_)});
    instances_ = objects_.buffer(packed.instanceRecordCount * sizeof(InstanceRecord), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    writeInstanceRecords(scene, static_cast<InstanceRecord*>(instances_.mapped));
    report->resources.push_back({"renderer.instances", deviceBytes(device, instances_)});
}

void SceneResources::createTextures(const scene::Scene& scene, FeatureReport* report) {
    VkDeviceSize stagingBytes = 4;  // the white texel
    for (size_t slot = 1; slot < slots_.size(); ++slot) stagingBytes += scene.textures[slots_[slot].sceneTexture].rgba.size();
    staging_ = objects_.buffer(stagingBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    const VkDevice device = objects_.device();
    report->resources.push_back({"renderer.texture_staging", deviceBytes(device, staging_)});
    VkDeviceSize offset = 0;
    const uint8_t white[4] = {255, 255, 255, 255};
    for (size_t slot = 0; slot < slots_.size(); ++slot) {
        const int t = slots_[slot].sceneTexture;
        const scene::Texture* tex = t >= 0 ? &scene.textures[t] : nullptr;
        const VkExtent2D extent = tex ? VkExtent2D{tex->width, tex->height} : VkExtent2D{1, 1};
        std::memcpy(static_cast<uint8_t*>(staging_.mapped) + offset, tex ? tex->rgba.data() : white,
                    tex ? tex->rgba.size() : sizeof white);
        textures_.push_back({objects_.image(slots_[slot].linear ? VK_FORMAT_R8G8B8A8_UNORM : VK_FORMAT_R8G8B8A8_SRGB, extent,
                                            VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                            VK_IMAGE_ASPECT_COLOR_BIT),
                             offset});
        offset += tex ? tex->rgba.size() : sizeof white;
        report->resources.push_back({!tex                   ? std::string("renderer.white_texture")
                                     : slots_[slot].linear ? "renderer.normal_map " + std::to_string(t)
                                                           : "renderer.texture " + std::to_string(t),
                                     deviceBytes(device, textures_.back().image)});
    }
}

uint32_t SceneResources::slotOf(int sceneTexture, bool linear) const {
    for (uint32_t slot = 1; slot < slots_.size(); ++slot)
        if (slots_[slot].sceneTexture == sceneTexture && slots_[slot].linear == linear) return slot;
    return 0;
}

void SceneResources::createTextureSets(const PackedScene& packed, VkDescriptorSetLayout layout) {
    VkSamplerCreateInfo info{.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = info.minFilter = VK_FILTER_LINEAR;
    info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    sampler_ = objects_.sampler(info);
    sets_.push_back({});
    for (const Draw& d : packed.draws) {
        const bool known = std::any_of(sets_.begin(), sets_.end(), [&](const TextureSet& t) {
            return t.baseColor == d.texture && t.normalMap == d.normalTexture;
        });
        if (!known) sets_.push_back({d.texture, d.normalTexture, VK_NULL_HANDLE});
    }
    const uint32_t count = uint32_t(sets_.size());
    const VkDescriptorPool pool = objects_.descriptorPool(count, {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 2 * count}});
    const std::vector<VkDescriptorSet> sets = objects_.allocateSets(pool, std::vector<VkDescriptorSetLayout>(count, layout));
    std::vector<VkDescriptorImageInfo> images(2 * count);
    std::vector<VkWriteDescriptorSet> writes(2 * count);
    for (uint32_t i = 0; i < count; ++i) {
        sets_[i].set = sets[i];
        const uint32_t slots[2] = {slotOf(sets_[i].baseColor, false), slotOf(sets_[i].normalMap, true)};
        for (uint32_t b = 0; b < 2; ++b) {
            images[2 * i + b] = {sampler_, textures_[slots[b]].image.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
            writes[2 * i + b] = {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = sets[i],
                                 .dstBinding = b == 0 ? kBindingBaseColor : kBindingNormalMap, .descriptorCount = 1,
                                 .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &images[2 * i + b]};
        }
    }
    vkUpdateDescriptorSets(objects_.device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
}

void SceneResources::recordUploads(VkCommandBuffer cmd) const {
    for (const Texture& t : textures_) {
        host::imageBarrier(cmd, t.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                           VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
        VkBufferImageCopy region{};
        region.bufferOffset = t.stagingOffset;
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        region.imageExtent = {t.image.extent.width, t.image.extent.height, 1};
        vkCmdCopyBufferToImage(cmd, staging_.buffer, t.image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
        host::imageBarrier(cmd, t.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                           VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                           VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    }
}

bool SceneResources::updateBakedAmbient(const scene::Scene& scene, const PackedScene& packed, uint32_t stride) {
    if (stride < kBakedVertexStride) return false;
    auto* bytes = static_cast<uint8_t*>(vertices_.mapped);
    for (const Draw& d : packed.draws) {
        const scene::Primitive& prim = scene.primitives[d.primitive];
        if (prim.ambientFront.size() != prim.positions.size() || prim.ambientBack.size() != prim.positions.size()) continue;
        for (size_t v = 0; v < prim.positions.size(); ++v) {
            uint8_t* vertex = bytes + (size_t(d.vertexOffset) + v) * stride;
            std::memcpy(vertex + offsetof(Vertex, ambientFront), &prim.ambientFront[v], sizeof(glm::vec3));
            std::memcpy(vertex + offsetof(Vertex, ambientBack), &prim.ambientBack[v], sizeof(glm::vec3));
        }
    }
    return true;
}

void SceneResources::bindGeometry(VkCommandBuffer cmd) const {
    const VkBuffer buffers[2] = {vertices_.buffer, instances_.buffer};
    const VkDeviceSize offsets[2] = {0, 0};
    vkCmdBindVertexBuffers(cmd, kBindingVertex, 2, buffers, offsets);
    vkCmdBindIndexBuffer(cmd, indices_.buffer, 0, VK_INDEX_TYPE_UINT32);
}

VkDescriptorSet SceneResources::textureSet(const Draw& draw) const {
    for (const TextureSet& t : sets_)
        if (t.baseColor == draw.texture && t.normalMap == draw.normalTexture) return t.set;
    return sets_[0].set;
}

}  // namespace canopy::render
