#include "readback.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <glm/gtc/packing.hpp>

namespace canopy::render {

namespace {

float srgbOetf(float linear) {
    const float c = std::clamp(std::isfinite(linear) ? linear : 0.f, 0.f, 1.f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

constexpr uint32_t kMarks = 4;

}  // namespace

std::vector<uint8_t> tonemapToSrgb8(const std::vector<float>& rgba) {
    std::vector<uint8_t> out(rgba.size());
    for (size_t i = 0; i < rgba.size(); i += 4) {
        for (int c = 0; c < 3; ++c) out[i + c] = uint8_t(std::lround(srgbOetf(rgba[i + c]) * 255.f));
        out[i + 3] = 255;
    }
    return out;
}

void Readback::recordCopy(VkCommandBuffer cmd, const ReadbackSource& s) {
    const VkDeviceSize size = VkDeviceSize(s.extent.width) * s.extent.height * s.bytesPerTexel;
    host::HostBuffer& buffer = buffers_[s.name];
    if (buffer.size < size) buffer = objects_.buffer(size, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    const VkImageAspectFlags barrierAspect = s.barrierAspect ? s.barrierAspect : s.aspect;
    host::imageBarrier(cmd, s.image, barrierAspect, s.layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, s.stage, s.access,
                       VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {s.aspect, 0, 0, 1};
    region.imageExtent = {s.extent.width, s.extent.height, 1};
    vkCmdCopyImageToBuffer(cmd, s.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer.buffer, 1, &region);
    // Back to where the frame left it, for whoever reads it next (the light map: the next light pass).
    host::imageBarrier(cmd, s.image, barrierAspect, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, s.layout, VK_PIPELINE_STAGE_2_COPY_BIT,
                       VK_ACCESS_2_TRANSFER_READ_BIT, s.stage, s.access);
}

void Readback::recordHostVisibility(VkCommandBuffer cmd) {
    host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                        VK_ACCESS_2_HOST_READ_BIT);
}

const uint8_t* Readback::bytes(const std::string& name) const {
    const auto it = buffers_.find(name);
    if (it == buffers_.end()) throw std::runtime_error("readback: '" + name + "' was not copied");
    return static_cast<const uint8_t*>(it->second.mapped);
}

void Readback::beginFrame(VkCommandBuffer cmd, bool timed) {
    timed_ = timed;
    if (!timed) return;
    if (timestamps_ == VK_NULL_HANDLE) timestamps_ = objects_.timestampPool(kMarks);
    vkCmdResetQueryPool(cmd, timestamps_, 0, kMarks);
}

void Readback::recordTimestamp(VkCommandBuffer cmd, FrameMark mark) const {
    if (timed_)
        vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps_, uint32_t(mark));
}

FrameTiming Readback::readTiming() const {
    uint64_t ticks[kMarks] = {};
    check(vkGetQueryPoolResults(objects_.device(), timestamps_, 0, kMarks, sizeof ticks, ticks, sizeof(uint64_t),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
    const double period = double(objects_.host().properties().limits.timestampPeriod);
    FrameTiming t;
    t.lightPassNs = double(ticks[1] - ticks[0]) * period;
    t.depthPassNs = double(ticks[2] - ticks[1]) * period;
    t.mainPassNs = double(ticks[3] - ticks[2]) * period;
    return t;
}

namespace {

// Bytes per texel of a light map's colour image, by encoding.
uint32_t lightMapTexelBytes(LightMapEncoding e) {
    switch (e) {
        case LightMapEncoding::Rgba32f: return 16;
        case LightMapEncoding::Rgba16f:
        case LightMapEncoding::Rgba16Unorm:
        case LightMapEncoding::Rg32fStencil: return 8;
        case LightMapEncoding::Rg16UnormStencil: return 4;
    }
    return 16;
}

// Channel c of texel i as stored: a float, a half float or a 16-bit UNORM.
float storedChannel(const uint8_t* texels, LightMapEncoding e, size_t i, uint32_t channels, uint32_t c) {
    if (e == LightMapEncoding::Rgba32f || e == LightMapEncoding::Rg32fStencil) {
        float v;
        std::memcpy(&v, texels + (i * channels + c) * 4, 4);
        return v;
    }
    uint16_t v;
    std::memcpy(&v, texels + (i * channels + c) * 2, 2);
    return e == LightMapEncoding::Rgba16f ? glm::unpackHalf1x16(v) : float(v) / 65535.f;
}

}  // namespace

void Readback::recordLightMapCopy(VkCommandBuffer cmd, const LightMapInfo& info, const ImageState& consumer) {
    recordCopy(cmd, {"light_map", info.image, info.extent, lightMapTexelBytes(info.encoding), VK_IMAGE_ASPECT_COLOR_BIT,
                     consumer.layout, consumer.stage, consumer.access});
    if (info.countImage == VK_NULL_HANDLE) return;
    // The count image's barriers name every aspect of its format (Canopy does the same: light_pass.cpp).
    const VkImageAspectFlags every = info.countFormat == VK_FORMAT_S8_UINT
                                         ? VkImageAspectFlags(VK_IMAGE_ASPECT_STENCIL_BIT)
                                         : VkImageAspectFlags(VK_IMAGE_ASPECT_DEPTH_BIT | VK_IMAGE_ASPECT_STENCIL_BIT);
    recordCopy(cmd, {"light_map_counts", info.countImage, info.extent, 1, VK_IMAGE_ASPECT_STENCIL_BIT, consumer.layout,
                     consumer.stage, consumer.access, every});
}

LightMapDump Readback::decodeLightMap(const LightMapInfo& info) const {
    LightMapDump dump;
    dump.width = info.extent.width;
    dump.height = info.extent.height;
    const size_t texelCount = size_t(dump.width) * dump.height;
    dump.rgba.resize(texelCount * 4);
    const uint8_t* texels = bytes("light_map");
    const bool stencil = info.countImage != VK_NULL_HANDLE;
    const uint8_t* counts = stencil ? bytes("light_map_counts") : nullptr;
    const uint32_t channels = stencil ? 2 : 4;
    const float scale = info.countScale > 0.f ? info.countScale : 1.f;
    for (size_t i = 0; i < texelCount; ++i) {
        dump.rgba[i * 4 + 0] = storedChannel(texels, info.encoding, i, channels, 0);
        dump.rgba[i * 4 + 1] = 1.f - storedChannel(texels, info.encoding, i, channels, 1);
        dump.rgba[i * 4 + 2] = (stencil ? float(counts[i]) : storedChannel(texels, info.encoding, i, channels, 3)) * scale;
        dump.rgba[i * 4 + 3] = 1.f;
    }
    std::memcpy(dump.worldToLight, info.worldToLight, sizeof dump.worldToLight);
    std::memcpy(dump.lightDirection, info.lightDirection, sizeof dump.lightDirection);
    return dump;
}

void Readback::readColor(VkExtent2D extent, RenderedImage* out) const {
    out->width = extent.width;
    out->height = extent.height;
    out->rgba.resize(size_t(extent.width) * extent.height * 4);
    std::memcpy(out->rgba.data(), bytes("color"), out->rgba.size() * sizeof(float));
    // Never hand NaN/Inf on: a broken pixel becomes black (and is counted: tests assert none).
    out->nonFiniteValues = 0;
    for (float& v : out->rgba)
        if (!std::isfinite(v)) v = 0.f, ++out->nonFiniteValues;
    out->rgba8 = tonemapToSrgb8(out->rgba);
}

size_t Readback::readAovs(VkExtent2D extent, uint32_t lightCount, AovImages* out) const {
    size_t nonFinite = 0;
    out->width = extent.width;
    out->height = extent.height;
    out->lightCount = lightCount;
    const size_t floats = size_t(extent.width) * extent.height * 4;
    std::vector<std::pair<const char*, std::vector<float>*>> planes = {
        {"aov_position", &out->position}, {"aov_normal", &out->normal}, {"aov_visibility", &out->visibility}};
    if (lightCount > 4) planes.push_back({"aov_visibility_1", &out->visibility4});
    for (const auto& [name, plane] : planes) {
        plane->resize(floats);
        std::memcpy(plane->data(), bytes(name), floats * sizeof(float));
        for (float& v : *plane)
            if (!std::isfinite(v)) v = 0.f, ++nonFinite;
    }
    return nonFinite;
}

}  // namespace canopy::render
