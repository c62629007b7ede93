#include "readback.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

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
    host::imageBarrier(cmd, s.image, s.aspect, s.layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, s.stage, s.access,
                       VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {s.aspect, 0, 0, 1};
    region.imageExtent = {s.extent.width, s.extent.height, 1};
    vkCmdCopyImageToBuffer(cmd, s.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer.buffer, 1, &region);
    // Back to where the frame left it, for whoever reads it next (the light map: the next light pass).
    host::imageBarrier(cmd, s.image, s.aspect, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, s.layout, VK_PIPELINE_STAGE_2_COPY_BIT,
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

LightMapDump Readback::decodeLightMap(const LightMapInfo& info) const {
    LightMapDump dump;
    dump.width = info.extent.width;
    dump.height = info.extent.height;
    dump.rgba.resize(size_t(dump.width) * dump.height * 4);
    const float* texels = reinterpret_cast<const float*>(bytes("light_map"));
    for (size_t i = 0; i < dump.rgba.size(); i += 4) {
        dump.rgba[i + 0] = texels[i + 0];
        dump.rgba[i + 1] = 1.f - texels[i + 1];
        dump.rgba[i + 2] = texels[i + 3];
        dump.rgba[i + 3] = 1.f;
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
