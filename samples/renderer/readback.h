// The readback stage: what a frame hands back to the CPU. Copies are recorded into the frame's own
// command buffer after the passes (render targets by name, the Canopy light map), into persistent
// host-visible buffers, and read once the frame's fence has signalled; GPU timestamps around the
// frame's stages come back the same way. A new attachment (an AOV) is one more ReadbackSource.
#pragma once

#include <canopy/canopy.h>
#include <canopy/single_tree.h>  // LightMapInfo: the one-layer view the dumps read

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "device_objects.h"

namespace canopy::render {

// GPU time of one frame, ns: the light-space passes (Canopy light pass and/or depth shadow map)
// and the main camera pass.
struct FrameTiming {
    double lightPassNs = 0.0;   // Canopy light pass (0 in baseline)
    double depthPassNs = 0.0;   // depth shadow map (all casters in baseline; occluders in Canopy)
    double mainPassNs = 0.0;
    // CPU wall time, ns (SceneRenderer::renderFrame): the per-instance lists (levels of detail, the
    // far tier's fades, the cascades' fit) before recording, and recording the command buffer (the
    // light pass's per-cascade culling and instance copies happen there). Not GPU time: a frame's
    // CPU and GPU work do not overlap in the sample renderer (one frame in flight).
    double cpuPrepareNs = 0.0;
    double cpuRecordNs = 0.0;
    double totalNs() const { return lightPassNs + depthPassNs + mainPassNs; }
};

// The decoded Canopy light map: R = Zn, G = Zf, B = opacity-weighted count, A = 1.
struct LightMapDump {
    uint32_t width = 0, height = 0;
    std::vector<float> rgba;
    float worldToLight[16]{};   // column-major
    float lightDirection[3]{};
};

// The per-pixel AOVs of a frame (RenderSettings::aovs), 4 floats per pixel each, row 0 = top.
struct AovImages {
    uint32_t width = 0, height = 0;
    uint32_t lightCount = 0;           // lights with a V
    std::vector<float> position;       // xyz world position of the visible surface, w class (0 nothing,
                                       // 1 foliage, 2 occluder, 3 receiver)
    std::vector<float> normal;         // xyz world shading normal (0 on nothing), w 0
    std::vector<float> visibility;     // V of lights 0..3 (1 = unshadowed, and on nothing)
    std::vector<float> visibility4;    // V of lights 4..7 (with more than 4 lights)
    bool empty() const { return width == 0; }
    // Light `light`'s V at pixel (x, y).
    float v(uint32_t x, uint32_t y, uint32_t light = 0) const {
        return (light < 4 ? visibility : visibility4)[(size_t(y) * width + x) * 4 + light % 4];
    }
    float surfaceClass(uint32_t x, uint32_t y) const { return position[(size_t(y) * width + x) * 4 + 3]; }
};

struct RenderedImage {
    uint32_t width = 0, height = 0;
    std::vector<float> rgba;     // linear, width*height*4, row 0 = top; alpha = 1 on geometry, 0 on sky
    std::vector<uint8_t> rgba8;  // tonemapped sRGB, see tonemapToSrgb8
    LightMapDump lightMap;       // when the frame asked for it (Canopy mode)
    AovImages aov;               // when the renderer has AOVs (RenderSettings::aovs)
    size_t nonFiniteValues = 0;  // NaN/Inf the frame produced (colour and AOVs), replaced by 0 in rgba/aov
};

// Tonemap to 8 bits: clamp linear RGB to [0,1], apply the sRGB OETF (IEC 61966-2-1 piecewise
// curve), round to nearest; alpha is written as 255 (the background is an opaque sky colour).
std::vector<uint8_t> tonemapToSrgb8(const std::vector<float>& rgba);

// An image to copy out, in the state the frame leaves it in (it is returned to that state).
struct ReadbackSource {
    std::string name;
    VkImage image = VK_NULL_HANDLE;
    VkExtent2D extent{};
    uint32_t bytesPerTexel = 16;
    VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT;  // the aspect copied
    VkImageLayout layout = VK_IMAGE_LAYOUT_UNDEFINED;
    VkPipelineStageFlags2 stage = VK_PIPELINE_STAGE_2_NONE;
    VkAccessFlags2 access = VK_ACCESS_2_NONE;
    VkImageAspectFlags barrierAspect = 0;  // the barriers' aspects (0: `aspect`); a depth/stencil format names both
};

// Timestamps a frame writes: before the light pass, after it, after the depth pass, after the main pass.
enum class FrameMark : uint32_t { Start = 0, LightPassDone = 1, DepthPassDone = 2, MainPassDone = 3 };

class Readback {
public:
    explicit Readback(host::VulkanHost& host) : objects_(host) {}

    void recordCopy(VkCommandBuffer cmd, const ReadbackSource& source);
    // After the copies: makes them visible to the host.
    static void recordHostVisibility(VkCommandBuffer cmd);
    // After the fence: the bytes of a source copied by the last frame.
    const uint8_t* bytes(const std::string& name) const;

    // Timestamps: a timed frame resets them at its start and writes one per mark (an untimed frame
    // writes none); read after the fence.
    void beginFrame(VkCommandBuffer cmd, bool timed);
    void recordTimestamp(VkCommandBuffer cmd, FrameMark mark) const;
    FrameTiming readTiming() const;

    // Copies light map `info` (its first layer) as "light_map" and, for the stencil encodings, its count
    // image's stencil aspect as "light_map_counts", then back to `consumer`.
    void recordLightMapCopy(VkCommandBuffer cmd, const LightMapInfo& info, const ImageState& consumer);
    // Decodes those copies in any encoding (canopy_layouts.h: Zn = R, Zf = 1 - G, W = the stored count x
    // info.countScale: A, or the stencil count N).
    LightMapDump decodeLightMap(const LightMapInfo& info) const;
    // The "color" copy as linear floats (NaN/Inf become black) and its tonemapped sRGB bytes.
    void readColor(VkExtent2D extent, RenderedImage* out) const;
    // The AOV copies ("aov_position", "aov_normal", "aov_visibility" and, past 4 lights,
    // "aov_visibility_1"); non-finite values become 0. Returns how many values were not finite.
    size_t readAovs(VkExtent2D extent, uint32_t lightCount, AovImages* out) const;

private:
    DeviceObjects objects_;
    std::map<std::string, host::HostBuffer> buffers_;
    VkQueryPool timestamps_ = VK_NULL_HANDLE;
    bool timed_ = false;
};

}  // namespace canopy::render
