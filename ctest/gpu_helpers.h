// Vulkan plumbing the tests and the measurement tools of ctest/ share: a compute kernel over
// storage buffers (plus an optional sampled image) on the host, uploading a small image, reading a
// light map back, and the GPU evaluators of glsl/canopy_lighting.glsl (ctest/glsl/lighting_eval.comp) and
// glsl/canopy_cascades.glsl (ctest/glsl/cascade_eval.comp).
// No gtest here: the bench tools link this too, so failures come back as values for callers to check.
#pragma once

#include <canopy/canopy.h>
#include <canopy/single_tree.h>  // LightMapInfo (readLightMap)

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "vulkan_host.h"

namespace canopy::test {

// One descriptor set with its layout and a pool holding just that set, and a pipeline layout over it
// with one push-constant range (none when pushBytes is 0): the shape of the tools' and tests' pipelines.
struct SetAndLayout {
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
};
// The VkResult of the first call that failed (what was made by then stays in `out` for destroy).
VkResult createSetAndLayout(VkDevice device, const std::vector<VkDescriptorSetLayoutBinding>& bindings,
                            VkShaderStageFlags pushStages, uint32_t pushBytes, SetAndLayout* out);
void destroy(VkDevice device, SetAndLayout& s);

// One compute pipeline, its descriptor set and layout: bindings 0 .. storageBuffers-1 are storage
// buffers, then (when sampledImage) `sampledImageCount` combined image samplers; `pushBytes` of push
// constants.
class ComputeKernel {
public:
    ComputeKernel(host::VulkanHost& host, const uint32_t* spirv, size_t spirvBytes, uint32_t storageBuffers,
                  bool sampledImage, uint32_t pushBytes, uint32_t sampledImageCount = 1);
    ~ComputeKernel();
    ComputeKernel(const ComputeKernel&) = delete;
    ComputeKernel& operator=(const ComputeKernel&) = delete;

    // Points the set at `buffers` (whole ranges, in binding order) and, when the kernel has them, the
    // images (`images` points at sampledImageCount infos, in binding order).
    void bind(std::initializer_list<VkBuffer> buffers, const VkDescriptorImageInfo* images = nullptr);
    // Dispatches ceil(invocations / 64) groups of 64, then makes the storage writes visible to the host
    // (the results are read through mapped memory after the fence).
    void record(VkCommandBuffer cmd, const void* push, uint32_t pushBytes, uint32_t invocations) const;

private:
    host::VulkanHost& host_;
    uint32_t storageBuffers_;
    uint32_t sampledImages_;
    SetAndLayout set_;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
};

// Copies `bytes` into a single-layer colour image (UNDEFINED before) and leaves it in
// SHADER_READ_ONLY_OPTIMAL, visible to sampled reads at `consumerStage`.
VkResult uploadImage(host::VulkanHost& host, VkImage image, VkExtent2D extent, const void* data, size_t bytes,
                     VkPipelineStageFlags2 consumerStage, VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT);

// The light map read back, from the layout it is in, as RGBA32F's texels whatever its encoding:
// (Zn, 1 - Zf, B, weighted count). RGBA16F from half floats; R16G16B16A16_UNORM from 16-bit integers
// (A x countScale); Rg32fStencil from the RG32F image (B = 1) and the stencil (N x countScale).
std::vector<float> readLightMap(host::VulkanHost& host, const LightMapInfo& info);
// Any encoded map (a single-tree map or the layers of a cascaded one): what readLightMap needs.
struct EncodedMap {
    VkImage image;
    VkFormat format;
    LightMapEncoding encoding;
    float countScale;
    VkImage countImage;
    VkFormat countFormat;
    VkExtent2D extent;
    VkImageLayout layout;
};
EncodedMap encodedMapOf(const LightMapInfo& info);
EncodedMap encodedMapOf(const LightCascadesInfo& info);
// Layer `layer` decoded as readLightMap does; the stencil counts of a layer (empty without).
std::vector<float> readEncodedLayer(host::VulkanHost& host, const EncodedMap& map, uint32_t layer);
std::vector<uint8_t> readStencilLayer(host::VulkanHost& host, const EncodedMap& map, uint32_t layer);
// Rg32fStencil: the stencil counts N, one byte per texel (empty for the other encodings).
std::vector<uint8_t> readLightMapStencil(host::VulkanHost& host, const LightMapInfo& info);

// ---- glsl/canopy_lighting.glsl on the GPU (ctest/glsl/lighting_eval.comp) ----
struct EvalCase {
    glm::vec4 a{0.f}, b{0.f}, c{0.f};
    glm::uvec4 op{0u};  // x = which function, y = flag (inside / frontFacing)
};
static_assert(sizeof(EvalCase) == 64);

enum EvalOp : uint32_t {
    kDepthFraction = 0,
    kReceiverFraction,
    kEq4,
    kTransmittance,
    kLeafTransmittance,
    kReceiverVisibility,
    kEq6,
    kEq2,
    kFetch,
    kIsEmpty,
    kLeafDepthAtTexel,    // a.xyz world point, b.xyz normal -> (depth, tolerance)
    kSteppedLeafFront,    // steppedCase, b.z = opacity
    kSteppedLeaf,         // steppedCase, b.z = alpha
    kSteppedReceiverFront,  // sampleCase, b.x = scene opacity
    kSteppedReceiver,     // sampleCase, b.x = scene alpha
    kSmoothWholeLeaves,   // a.x
    kFetchScaled,         // a.xyz world point, a.w = map (0 RGBA32F, 1 RGBA16F, 2 R16G16B16A16_UNORM), b.x = countScale
    kFetchStencil         // a.xyz world point, a.w = depths (0 RG32F, 1 R16G16_UNORM), b.x = countScale, + the S8_UINT counts
};

// A light sample case: (Zn, Zf, count, Zx), inside flag, alpha.
EvalCase sampleCase(EvalOp op, float zn, float zf, float count, float zx, float alpha, bool inside = true);
// A stepped-model case: sample (Zn, Zf, count, zLeaf), the leaf depth on the texel's ray with its
// tolerance in b.xy, b.z = alpha (kSteppedLeaf) or opacity (kSteppedLeafFront).
EvalCase steppedCase(EvalOp op, float zn, float zf, float count, float zLeaf, float tolerance, float alphaOrOpacity,
                     bool inside = true);
// A case of plain arguments (x, y, z).
EvalCase argsCase(EvalOp op, float x, float y, float z);
// An Eq. 6 case: light L, normal, direction to the light, thickness s_i and exit distance s_o.
EvalCase eq6Case(float light, glm::vec3 normal, glm::vec3 toLight, float thickness, float outDistance);

// The evaluator with a 4x4 RGBA32F light map of known texels (for kFetch) and its worldToLight, plus
// the same texels in every other encoding (kFetchScaled, kFetchStencil). Its Vulkan objects must go
// before the host's device.
class ShadingEvaluator {
public:
    static constexpr uint32_t kMapSize = 4;
    std::vector<float> mapTexels;  // RGBA per texel, row-major (y then x)
    std::vector<float> halfTexels, unormTexels;  // what the RGBA16F / UNORM maps hold, decoded on the CPU
    glm::mat4 worldToLight{1.f};

    explicit ShadingEvaluator(host::VulkanHost& host);
    ~ShadingEvaluator();
    ShadingEvaluator(const ShadingEvaluator&) = delete;
    ShadingEvaluator& operator=(const ShadingEvaluator&) = delete;

    // Runs the cases; returns 2 vec4 per case.
    std::vector<glm::vec4> run(const std::vector<EvalCase>& cases);

private:
    host::VulkanHost& host_;
    host::HostImage image_{};
    host::HostImage encoded_[5]{};  // RGBA16F, R16G16B16A16_UNORM, RG32F, S8_UINT, R16G16_UNORM
    VkSampler sampler_ = VK_NULL_HANDLE;
    ComputeKernel kernel_;
};

// ---- glsl/canopy_cascades.glsl on the GPU (ctest/glsl/cascade_eval.comp) ----
// At each point (xyz world, w = leaf transparency alpha) against the cascaded map of `info` (in a
// shader-readable layout): x = cascade chosen (-1 outside), y = blend weight of the next, z = leaf
// transmittance (canopyCascadeLeafTransmittance), w = receiver visibility. Empty on failure.
std::vector<glm::vec4> evaluateCascades(host::VulkanHost& host, const LightCascadesInfo& info, const std::vector<glm::vec4>& points);

}  // namespace canopy::test
