#include "peer_gpu.h"

#include <canopy/canopy_layouts.h>

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "bench_depth_frag.h"
#include "bench_position_vert.h"
#include "bench_raster_vert.h"
#include "peer_vk.h"
#include "peers_deep_opacity_frag.h"
#include "peers_fourier_frag.h"
#include "peers_hashed_frag.h"
#include "peers_hashed_vert.h"
#include "peers_init_frag.h"
#include "peers_init_vert.h"
#include "peers_moments_frag.h"
#include "peers_opacity_slices_frag.h"

namespace canopy::peers {

const std::vector<MethodSpec>& allMethods() {
    static const std::vector<MethodSpec> methods = {
        {"canopy_stepped", "Canopy, stepped model", Technique::Canopy, 2},
        {"canopy_transmittance", "Canopy, transmittance model", Technique::Canopy, 0},
        {"canopy_eq4", "Canopy, Eq. 4 as written", Technique::Canopy, 1},
        {"shadow_map_pcf", "depth shadow map, 3x3 PCF", Technique::DepthPcf, 0},
        {"opacity_shadow_maps_8", "opacity shadow maps, 8 slices", Technique::OpacitySlices, 8},
        {"opacity_shadow_maps_16", "opacity shadow maps, 16 slices", Technique::OpacitySlices, 16},
        {"deep_opacity_maps_3", "deep opacity maps, 3 layers", Technique::DeepOpacity, 3},
        {"fourier_opacity_maps_7", "Fourier opacity maps, 7 coefficients", Technique::Fourier, 7},
        {"moment_shadow_maps_4", "moment shadow maps, 4 moments (translucent occluders)", Technique::Moments, 0},
        {"moment_shadow_maps_4_interp", "moment shadow maps, 4 moments, between the bounds", Technique::Moments, 1},
        {"hashed_shadow_map", "hashed shadow map, 3x3 PCF", Technique::Hashed, 1},
        {"hashed_shadow_map_temporal", "hashed shadow map, 8-frame temporal mean", Technique::HashedTemporal, 8},
    };
    return methods;
}

namespace {

// Colour layers of a peer's map (4 values each) and whether it has a depth target.
uint32_t colourLayersOf(const MethodSpec& m) {
    switch (m.technique) {
        case Technique::OpacitySlices: return m.parameter / 4;
        case Technique::DeepOpacity: return 1;
        case Technique::Fourier: return 2;
        case Technique::Moments: return 1;  // RGBA32F moments (and the R32F zeroth moment, Targets::zeroth)
        default: return 0;
    }
}
bool hasDepthTarget(const MethodSpec& m) {
    return m.technique == Technique::DepthPcf || m.technique == Technique::DeepOpacity || m.technique == Technique::Hashed ||
           m.technique == Technique::HashedTemporal;
}

double rowLength(const float m[16], int row) {
    return std::sqrt(double(m[row]) * m[row] + double(m[4 + row]) * m[4 + row] + double(m[8 + row]) * m[8 + row]);
}

struct Targets {
    LayeredImage colour, depth;
    LayeredImage zeroth;  // moment shadow maps: the zeroth moment (total optical depth), R32F
};

// Moment shadow maps keep 32-bit moments whatever --maps says: the fourth power of depth in 16 bits
// would need the papers' quantisation transform, which is not implemented here.
constexpr VkFormat kMomentFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
constexpr VkFormat kZerothMomentFormat = VK_FORMAT_R32_SFLOAT;

constexpr VkImageUsageFlags kColourUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
constexpr VkImageUsageFlags kDepthUsage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;

}  // namespace

MethodCost costOf(const MethodSpec& m, uint32_t colourTexelBytes) {
    switch (m.technique) {
        case Technique::Canopy: return {1, 1, 16};   // RGBA32F (canopy_layouts.h)
        case Technique::DepthPcf: return {1, 1, 4};  // D32
        case Technique::DeepOpacity: return {2, 2, 4 + colourTexelBytes};
        case Technique::Moments: return {1, 2, 16 + 4};  // RGBA32F + R32F
        case Technique::Hashed:
        case Technique::HashedTemporal: return {1, 1, 4};  // D32 (the temporal mean lives in the engine's TAA history)
        case Technique::WoodOnly: return {0, 0, 0};
        default: return {1, colourLayersOf(m), colourLayersOf(m) * colourTexelBytes};
    }
}

void fitOrthographic(const glm::dvec3& direction, const glm::dvec3& lo, const glm::dvec3& hi, float out[16]) {
    const glm::dvec3 d = glm::normalize(direction);
    const glm::dvec3 helper = std::abs(d.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 ax = glm::normalize(glm::cross(helper, d)), ay = glm::cross(d, ax);
    glm::dvec3 l(INFINITY), h(-INFINITY);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 p(corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z);
        const glm::dvec3 q(glm::dot(p, ax), glm::dot(p, ay), glm::dot(p, d));
        l = glm::min(l, q);
        h = glm::max(h, q);
    }
    const glm::dvec3 margin = glm::max((h - l) * 0.01, glm::dvec3(1e-6));
    l -= margin;
    h += margin;
    const glm::dvec3 scale(2.0 / (h.x - l.x), 2.0 / (h.y - l.y), 1.0 / (h.z - l.z));
    double m[16] = {};
    for (int k = 0; k < 3; ++k) {
        m[4 * k + 0] = scale.x * ax[k];
        m[4 * k + 1] = scale.y * ay[k];
        m[4 * k + 2] = scale.z * d[k];
    }
    m[12] = -l.x * scale.x - 1.0;
    m[13] = -l.y * scale.y - 1.0;
    m[14] = -l.z * scale.z;
    m[15] = 1.0;
    for (int i = 0; i < 16; ++i) out[i] = float(m[i]);
}

// ---------------------------------------------------------------------------------------------------

struct PeerPasses::Impl {
    host::VulkanHost& host;
    Context* context;
    const PeerScene& scene;
    VkFormat colourFormat;
    bool masks = false;
    host::HostBuffer foliageVertices, foliageIndices, woodVertices;
    uint32_t foliageIndexCount = 0, woodVertexCount = 0;
    LayeredImage maskArray, placeholderDepth;
    VkSampler maskSampler = VK_NULL_HANDLE, mapSampler = VK_NULL_HANDLE;
    SetAndLayout raster;   // binding 0: alpha masks, 1: the deep opacity pass's z0
    std::map<std::string, VkPipeline> pipelines;
    std::vector<std::pair<void (*)(LightPassDesc*), bench::SingleTreePassPtr>> canopyPasses;
    std::map<std::string, Targets> targets;
    LayeredImage wood;
    TimestampPair stamps;
    bool initByDraw = true;
    float deepLayerSize = 0.08f;
    float momentOverestimation = 0.25f;
    float biasTexels = 2.f;
    float slopeBias = 2.f;
    float hashCell = 0.f;   // hashed shadow maps: the hash grid's cell (world units), set per render
    uint32_t hashSeed = 0;  // hashed shadow maps: the frame's seed, set per render

    Impl(host::VulkanHost& h, Context* c, const PeerScene& s, VkFormat format)
        : host(h), context(c), scene(s), colourFormat(format), stamps(h) {}
    ~Impl();

    void uploadGeometry();
    void createMaskArray();
    void createLayout();
    void bindFirstDepth(VkImageView view);
    VkPipeline pipeline(const std::string& key);
    VkPipeline createPipeline(const std::string& key);
    Targets& targetsFor(const MethodSpec& m, uint32_t size);
    void destroyTargets();

    void beginRendering(VkCommandBuffer cmd, const LayeredImage* colour, const LayeredImage* depth, uint32_t size,
                        const LayeredImage* extraColour = nullptr) const;
    void drawFoliage(VkCommandBuffer cmd, VkPipeline p, const float worldToLight[16], uint32_t size) const;
    void drawInit(VkCommandBuffer cmd, const std::string& key);
    void recordPeer(VkCommandBuffer cmd, const MethodSpec& m, Targets& t, const float worldToLight[16], uint32_t size);
};

PeerPasses::Impl::~Impl() {
    const VkDevice d = host.device();
    canopyPasses.clear();
    destroyTargets();
    peers::destroy(host, wood);
    for (auto& [key, p] : pipelines) vkDestroyPipeline(d, p, nullptr);
    peers::destroy(d, raster);
    vkDestroySampler(d, maskSampler, nullptr);
    vkDestroySampler(d, mapSampler, nullptr);
    peers::destroy(host, maskArray);
    peers::destroy(host, placeholderDepth);
    host.destroy(foliageVertices);
    host.destroy(foliageIndices);
    host.destroy(woodVertices);
}

void PeerPasses::Impl::uploadGeometry() {
    const std::vector<bench::PackedVertex> vertices = bench::packVertices(scene.foliage);
    foliageVertices = host.createBuffer(std::max<size_t>(vertices.size(), 1) * sizeof vertices[0], VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    // memcpy from an empty vector's data() (null) is undefined even for 0 bytes (UBSan): copy only what exists.
    if (!vertices.empty()) std::memcpy(foliageVertices.mapped, vertices.data(), vertices.size() * sizeof vertices[0]);
    const auto& indices = scene.foliage.indices;
    foliageIndices = host.createBuffer(std::max<size_t>(indices.size(), 1) * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, true);
    if (!indices.empty()) std::memcpy(foliageIndices.mapped, indices.data(), indices.size() * 4);
    foliageIndexCount = uint32_t(indices.size());
    // The wood: position only (the occluder map reads nothing else), one vertex per corner.
    std::vector<bench::PackedVertex> woodPacked(scene.wood.size());
    for (size_t v = 0; v < scene.wood.size(); ++v) {
        for (int k = 0; k < 3; ++k) woodPacked[v].position[k] = float(scene.wood[v][k]);
        woodPacked[v].maskLayer = kNoMask;
        woodPacked[v].opacity = 1.f;
    }
    woodVertices = host.createBuffer(std::max<size_t>(woodPacked.size(), 1) * sizeof(bench::PackedVertex),
                                     VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    if (!woodPacked.empty())  // a scene without wood (the analytic stacks) has none to copy
        std::memcpy(woodVertices.mapped, woodPacked.data(), woodPacked.size() * sizeof(bench::PackedVertex));
    woodVertexCount = uint32_t(woodPacked.size());
}

// The foliage's masks as one R8 array image (every layer), or one opaque texel when it has none.
void PeerPasses::Impl::createMaskArray() {
    const scene::CanopyGeometry& g = scene.foliage;
    masks = g.maskLayersCount > 0 && !g.maskAlpha.empty();
    const uint32_t w = masks ? g.maskWidth : 1, h = masks ? g.maskHeight : 1, layers = masks ? g.maskLayersCount : 1;
    maskArray = createLayeredImage(host, VK_FORMAT_R8_UNORM, w, h, layers, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    const size_t bytes = size_t(w) * h * layers;
    host::HostBuffer staging = host.createBuffer(bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    if (masks) std::memcpy(staging.mapped, g.maskAlpha.data(), bytes);
    else static_cast<uint8_t*>(staging.mapped)[0] = 255;
    placeholderDepth = createLayeredImage(host, VK_FORMAT_D32_SFLOAT, 1, 1, 1, kDepthUsage);
    host.submitAndWait([&](VkCommandBuffer cmd) {
        layerBarrier(cmd, maskArray, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, 0,
                     VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
        VkBufferImageCopy region{};
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, layers};
        region.imageExtent = {w, h, 1};
        vkCmdCopyBufferToImage(cmd, staging.buffer, maskArray.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
        layerBarrier(cmd, maskArray, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                     VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                     VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        // The deep-opacity input before the first deep-opacity pass binds its own: never read.
        layerBarrier(cmd, placeholderDepth, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                     VK_PIPELINE_STAGE_2_NONE, 0, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    });
    host.destroy(staging);
    // The light pass's mask sampler (module/core/geometry_upload.cpp): linear, repeat.
    VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    si.magFilter = si.minFilter = VK_FILTER_LINEAR;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    if (vkCreateSampler(host.device(), &si, nullptr, &maskSampler) != VK_SUCCESS) throw std::runtime_error("vkCreateSampler failed");
    // The maps are read texel by texel: nearest, clamp.
    si.magFilter = si.minFilter = VK_FILTER_NEAREST;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    if (vkCreateSampler(host.device(), &si, nullptr, &mapSampler) != VK_SUCCESS) throw std::runtime_error("vkCreateSampler failed");
}

void PeerPasses::Impl::createLayout() {
    raster = createSetAndLayout(
        host.device(),
        {{layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}},
        VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, sizeof(layout::LightPassPush));
    writeImage(host.device(), raster.set, layout::kBindingAlphaMasks, maskSampler, maskArray.arrayView);
    bindFirstDepth(placeholderDepth.layerViews[0]);
}

// Binding 1 (the deep-opacity pass's z0). Updated between submissions only: every render waits.
void PeerPasses::Impl::bindFirstDepth(VkImageView view) { writeImage(host.device(), raster.set, 1, mapSampler, view); }

VkPipeline PeerPasses::Impl::pipeline(const std::string& key) {
    auto it = pipelines.find(key);
    if (it != pipelines.end()) return it->second;
    VkPipeline p = createPipeline(key);
    pipelines[key] = p;
    return p;
}

namespace {

// What a pipeline of canopy_peers is made of, by key: "depth" (foliage, alpha-tested: the deep
// opacity maps' z0), "shadow" (the same with slope-scaled depth bias: the depth shadow map), "wood"
// (position only, slope-scaled bias: the occluder map), "slices8", "slices16", "deep", "fourier", "init1".."init4" (the zero-initialising
// draw over N colour layers), "moments" and "init_moments" (the moment shadow map's RGBA32F + R32F
// targets), "hashed" (the hashed shadow map: depth, slope-scaled bias, the hash in the fragment stage).
struct PipelineRecipe {
    const uint32_t* vs = bench_raster_vert;
    size_t vsBytes = sizeof bench_raster_vert;
    const uint32_t* fs = nullptr;  // none: no fragment stage (depth only, without masks)
    size_t fsBytes = 0;
    uint32_t colourCount = 0, slices = 0, vertexAttributes = 4;  // 0: no vertex input, 1: position, 5: + leaf id
    bool depth = false, blend = true, alphaWritten = true;
    bool momentTargets = false;  // attachments kMomentFormat + kZerothMomentFormat instead of the peers' colour format
    bool slopeBias = false;  // the rasteriser's slope-scaled depth bias (shadow maps, not the deep opacity z0)
};

PipelineRecipe recipeFor(const std::string& key, bool masks) {
    PipelineRecipe r;
    if (key == "depth" || key == "shadow" || key == "wood") {
        r.depth = true;
        r.slopeBias = key != "depth";
        if (key == "wood" || !masks) r.vs = bench_position_vert, r.vsBytes = sizeof bench_position_vert, r.vertexAttributes = 1;
        else r.fs = bench_depth_frag, r.fsBytes = sizeof bench_depth_frag;
    } else if (key == "slices8" || key == "slices16") {
        r.slices = key == "slices8" ? 8 : 16;
        r.colourCount = r.slices / 4, r.fs = peers_opacity_slices_frag, r.fsBytes = sizeof peers_opacity_slices_frag;
    } else if (key == "deep") {
        r.colourCount = 1, r.fs = peers_deep_opacity_frag, r.fsBytes = sizeof peers_deep_opacity_frag;
        r.alphaWritten = false;  // three layers in RGB
    } else if (key == "fourier") {
        r.colourCount = 2, r.fs = peers_fourier_frag, r.fsBytes = sizeof peers_fourier_frag;
    } else if (key == "moments") {
        r.colourCount = 2, r.fs = peers_moments_frag, r.fsBytes = sizeof peers_moments_frag, r.momentTargets = true;
    } else if (key == "hashed") {
        r.depth = r.slopeBias = true;
        r.vs = peers_hashed_vert, r.vsBytes = sizeof peers_hashed_vert, r.vertexAttributes = 5;
        r.fs = peers_hashed_frag, r.fsBytes = sizeof peers_hashed_frag;
    } else if (key.rfind("init", 0) == 0) {
        r.momentTargets = key == "init_moments";
        r.colourCount = r.momentTargets ? 2 : uint32_t(std::stoul(key.substr(4)));
        r.fs = peers_init_frag, r.fsBytes = sizeof peers_init_frag;
        r.vs = peers_init_vert, r.vsBytes = sizeof peers_init_vert, r.vertexAttributes = 0, r.blend = false;
    } else {
        throw std::runtime_error("canopy_peers: no pipeline " + key);
    }
    return r;
}

}  // namespace

VkPipeline PeerPasses::Impl::createPipeline(const std::string& key) {
    const VkDevice d = host.device();
    const PipelineRecipe r = recipeFor(key, masks);
    const VkShaderModule vs = shaderModule(d, r.vs, r.vsBytes);
    const VkShaderModule fm = r.fs ? shaderModule(d, r.fs, r.fsBytes) : VK_NULL_HANDLE;
    const uint32_t specData[2] = {masks ? VK_TRUE : VK_FALSE, r.slices};
    const VkSpecializationMapEntry entries[2] = {{layout::kSpecUseAlphaMask, 0, 4}, {10, 4, 4}};
    const VkSpecializationInfo spec{r.slices ? 2u : 1u, entries, sizeof specData, specData};
    const VkPipelineShaderStageCreateInfo stages[2] = {
        {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, vs, "main", &spec},
        {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT, fm, "main", &spec}};
    const VkVertexInputBindingDescription binding{0, layout::kVertexStride, VK_VERTEX_INPUT_RATE_VERTEX};
    const VkVertexInputAttributeDescription attributes[] = {
        {layout::kAttrPosition, 0, VK_FORMAT_R32G32B32_SFLOAT, layout::kOffsetPosition},
        {layout::kAttrTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, layout::kOffsetTexcoord},
        {layout::kAttrMaskLayer, 0, VK_FORMAT_R32_UINT, layout::kOffsetMaskLayer},
        {layout::kAttrOpacity, 0, VK_FORMAT_R32_SFLOAT, layout::kOffsetOpacity},
        {layout::kAttrLeafId, 0, VK_FORMAT_R32_UINT, layout::kOffsetLeafId},  // read by the hashed map alone (5 attributes)
    };
    const VkPipelineVertexInputStateCreateInfo vertexInput{
        .sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO,
        .vertexBindingDescriptionCount = r.vertexAttributes ? 1u : 0u, .pVertexBindingDescriptions = &binding,
        .vertexAttributeDescriptionCount = r.vertexAttributes, .pVertexAttributeDescriptions = attributes};
    const VkPipelineInputAssemblyStateCreateInfo ia{.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO,
                                                    .topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST};
    const VkPipelineViewportStateCreateInfo vp{.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO,
                                               .viewportCount = 1, .scissorCount = 1};
    // Leaves (and the wood's inside) cast shadows from both faces, as in Canopy's pass.
    const VkPipelineRasterizationStateCreateInfo rs{.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO,
                                                    .polygonMode = VK_POLYGON_MODE_FILL, .cullMode = VK_CULL_MODE_NONE,
                                                    .depthBiasEnable = r.slopeBias, .depthBiasSlopeFactor = slopeBias,
                                                    .lineWidth = 1.f};
    const VkPipelineMultisampleStateCreateInfo ms{.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO,
                                                  .rasterizationSamples = VK_SAMPLE_COUNT_1_BIT};
    const VkPipelineDepthStencilStateCreateInfo ds{.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO,
                                                   .depthTestEnable = r.depth, .depthWriteEnable = r.depth,
                                                   .depthCompareOp = VK_COMPARE_OP_LESS};
    // Every peer accumulates optical depth: blend ADD (the initialising draw writes without blending).
    const VkPipelineColorBlendAttachmentState blend{
        .blendEnable = r.blend, .srcColorBlendFactor = VK_BLEND_FACTOR_ONE, .dstColorBlendFactor = VK_BLEND_FACTOR_ONE,
        .colorBlendOp = VK_BLEND_OP_ADD, .srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE, .dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE,
        .alphaBlendOp = VK_BLEND_OP_ADD,
        .colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                          (r.alphaWritten ? uint32_t(VK_COLOR_COMPONENT_A_BIT) : 0u)};
    const VkPipelineColorBlendAttachmentState blends[4] = {blend, blend, blend, blend};
    const VkPipelineColorBlendStateCreateInfo cb{.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO,
                                                 .attachmentCount = r.colourCount, .pAttachments = blends};
    const VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    const VkPipelineDynamicStateCreateInfo dyn{.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO,
                                               .dynamicStateCount = 2, .pDynamicStates = dynamicStates};
    const VkFormat formats[4] = {r.momentTargets ? kMomentFormat : colourFormat, r.momentTargets ? kZerothMomentFormat : colourFormat,
                                 colourFormat, colourFormat};
    const VkPipelineRenderingCreateInfo rendering{.sType = VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO,
                                                  .colorAttachmentCount = r.colourCount, .pColorAttachmentFormats = formats,
                                                  .depthAttachmentFormat = r.depth ? VK_FORMAT_D32_SFLOAT : VK_FORMAT_UNDEFINED};
    const VkGraphicsPipelineCreateInfo info{.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, .pNext = &rendering,
                                            .stageCount = fm ? 2u : 1u, .pStages = stages, .pVertexInputState = &vertexInput,
                                            .pInputAssemblyState = &ia, .pViewportState = &vp, .pRasterizationState = &rs,
                                            .pMultisampleState = &ms, .pDepthStencilState = &ds, .pColorBlendState = &cb,
                                            .pDynamicState = &dyn, .layout = raster.layout};
    VkPipeline p = VK_NULL_HANDLE;
    const VkResult vr = vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &info, nullptr, &p);
    vkDestroyShaderModule(d, vs, nullptr);
    if (fm) vkDestroyShaderModule(d, fm, nullptr);
    if (vr != VK_SUCCESS) throw std::runtime_error("canopy_peers: pipeline " + key + ": VkResult " + std::to_string(int(vr)));
    return p;
}

Targets& PeerPasses::Impl::targetsFor(const MethodSpec& m, uint32_t size) {
    auto it = targets.find(m.name);
    if (it != targets.end()) return it->second;
    Targets t;
    if (m.technique == Technique::Moments) {
        t.colour = createLayeredImage(host, kMomentFormat, size, size, 1, kColourUsage);
        t.zeroth = createLayeredImage(host, kZerothMomentFormat, size, size, 1, kColourUsage);
    } else if (const uint32_t layers = colourLayersOf(m)) {
        t.colour = createLayeredImage(host, colourFormat, size, size, layers, kColourUsage);
    }
    if (hasDepthTarget(m)) t.depth = createLayeredImage(host, VK_FORMAT_D32_SFLOAT, size, size, 1, kDepthUsage);
    return targets[m.name] = t;
}

void PeerPasses::Impl::destroyTargets() {
    // The set must not keep a destroyed view: lavapipe reads every descriptor of a set when it is bound.
    if (raster.set) bindFirstDepth(placeholderDepth.layerViews[0]);
    for (auto& [name, t] : targets) {
        peers::destroy(host, t.colour);
        peers::destroy(host, t.depth);
        peers::destroy(host, t.zeroth);
    }
    targets.clear();
}

void PeerPasses::Impl::beginRendering(VkCommandBuffer cmd, const LayeredImage* colour, const LayeredImage* depth,
                                      uint32_t size, const LayeredImage* extraColour) const {
    VkRenderingAttachmentInfo colourAttachments[4]{};
    const uint32_t layers = colour ? colour->layers : 0;
    const uint32_t colourCount = layers + (extraColour ? 1 : 0);  // the extra one (a single layer) after the layers
    for (uint32_t a = 0; a < colourCount; ++a) {
        colourAttachments[a].sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
        colourAttachments[a].imageView = a < layers ? colour->layerViews[a] : extraColour->layerViews[0];
        colourAttachments[a].imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        // On a CPU device the map starts at zero by a draw (drawInit), as Canopy's does.
        colourAttachments[a].loadOp = initByDraw ? VK_ATTACHMENT_LOAD_OP_DONT_CARE : VK_ATTACHMENT_LOAD_OP_CLEAR;
        colourAttachments[a].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        colourAttachments[a].clearValue.color = VkClearColorValue{{0.f, 0.f, 0.f, 0.f}};
    }
    VkRenderingAttachmentInfo depthAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, {size, size}};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = colourCount;
    rendering.pColorAttachments = colourAttachments;
    if (depth) {
        depthAttachment.imageView = depth->layerViews[0];
        depthAttachment.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depthAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;  // 4-byte texels: lavapipe's fast fill
        depthAttachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        depthAttachment.clearValue.depthStencil = {1.f, 0};
        rendering.pDepthAttachment = &depthAttachment;
    }
    vkCmdBeginRendering(cmd, &rendering);
    const VkViewport viewport{0.f, 0.f, float(size), float(size), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, {size, size}};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, raster.layout, 0, 1, &raster.set, 0, nullptr);
}

void PeerPasses::Impl::drawFoliage(VkCommandBuffer cmd, VkPipeline p, const float worldToLight[16], uint32_t) const {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
    layout::LightPassPush push{};
    push.worldToLight = glm::make_mat4(worldToLight);
    push.maskCutoff = glm::vec4(scene.foliage.maskCutoff, 0.f, deepLayerSize, 0.f);
    push.windVector = glm::vec4(hashCell, float(hashSeed), 0.f, 0.f);  // the hashed map's (peers_hashed.frag)
    vkCmdPushConstants(cmd, raster.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
    const VkDeviceSize offset = 0;
    vkCmdBindVertexBuffers(cmd, 0, 1, &foliageVertices.buffer, &offset);
    vkCmdBindIndexBuffer(cmd, foliageIndices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, foliageIndexCount, 1, 0, 0, 0);
}

void PeerPasses::Impl::drawInit(VkCommandBuffer cmd, const std::string& key) {
    if (!initByDraw) return;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline(key));
    vkCmdDraw(cmd, 3, 1, 0, 0);
}

namespace {
constexpr VkPipelineStageFlags2 kReaders = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
constexpr VkPipelineStageFlags2 kDepthStages =
    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
constexpr VkAccessFlags2 kDepthAccess =
    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
constexpr VkAccessFlags2 kColourAccess = VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;

// The previous contents are discarded; only the previous readers (evaluation, deep-opacity pass) must be done.
void toAttachment(VkCommandBuffer cmd, const LayeredImage& image) {
    if (image.aspect == VK_IMAGE_ASPECT_DEPTH_BIT)
        layerBarrier(cmd, image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, kReaders, 0, kDepthStages,
                     kDepthAccess);
    else
        layerBarrier(cmd, image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, kReaders, 0,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, kColourAccess);
}

void toShaderRead(VkCommandBuffer cmd, const LayeredImage& image) {
    if (image.aspect == VK_IMAGE_ASPECT_DEPTH_BIT)
        layerBarrier(cmd, image, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, kDepthStages,
                     VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, kReaders, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    else
        layerBarrier(cmd, image, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, kReaders,
                     VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
}
}  // namespace

// The raster passes of one peer between the two timestamps.
void PeerPasses::Impl::recordPeer(VkCommandBuffer cmd, const MethodSpec& m, Targets& t, const float worldToLight[16],
                                  uint32_t size) {
    if (t.depth.image) {  // depth shadow map, hashed shadow map, or the deep opacity map's first pass (z0)
        const bool hashed = m.technique == Technique::Hashed || m.technique == Technique::HashedTemporal;
        beginRendering(cmd, nullptr, &t.depth, size);
        drawFoliage(cmd, pipeline(m.technique == Technique::DepthPcf ? "shadow" : hashed ? "hashed" : "depth"), worldToLight, size);
        vkCmdEndRendering(cmd);
        toShaderRead(cmd, t.depth);
    }
    if (!t.colour.image) return;
    const bool moments = m.technique == Technique::Moments;
    const char* key = m.technique == Technique::OpacitySlices ? (m.parameter == 8 ? "slices8" : "slices16")
                      : m.technique == Technique::DeepOpacity ? "deep"
                      : moments                               ? "moments"
                                                              : "fourier";
    beginRendering(cmd, &t.colour, nullptr, size, moments ? &t.zeroth : nullptr);
    drawInit(cmd, moments ? std::string("init_moments") : "init" + std::to_string(t.colour.layers));
    drawFoliage(cmd, pipeline(key), worldToLight, size);
    vkCmdEndRendering(cmd);
    toShaderRead(cmd, t.colour);
    if (moments) toShaderRead(cmd, t.zeroth);
}

// ---------------------------------------------------------------------------------------------------

PeerPasses::PeerPasses(host::VulkanHost& host, Context* context, const PeerScene& scene,
                       const std::vector<MethodSpec>& methods, const PeerOptions& options)
    : impl_(std::make_unique<Impl>(host, context, scene,
                                   options.sixteenBitMaps ? VK_FORMAT_R16G16B16A16_SFLOAT : VK_FORMAT_R32G32B32A32_SFLOAT)) {
    impl_->deepLayerSize = options.deepLayerSize;
    impl_->momentOverestimation = options.momentOverestimation;
    impl_->biasTexels = options.biasTexels;
    impl_->slopeBias = options.slopeBias;
    impl_->uploadGeometry();
    impl_->createMaskArray();
    impl_->createLayout();
    for (const MethodSpec& m : methods) {
        if (m.technique != Technique::Canopy) continue;
        bool have = false;
        for (auto& [configure, pass] : impl_->canopyPasses) have = have || configure == m.configure;
        if (have) continue;
        LightPassDesc desc;
        desc.geometry = scene.foliage.geometry();
        desc.masks = scene.foliage.masks();
        desc.width = desc.height = options.firstSize;
        if (m.configure) m.configure(&desc);
        SingleTreeLightPass* raw = nullptr;
        if (createLightPass(context, desc, &raw) != Result::Success) {
            std::fprintf(stderr, "canopy_peers: error: createLightPass failed for %s\n", m.name);
            return;
        }
        impl_->canopyPasses.emplace_back(m.configure, bench::SingleTreePassPtr(raw));
    }
    if (impl_->canopyPasses.empty()) {
        std::fprintf(stderr, "canopy_peers: error: no Canopy method selected (its pass gives everyone's light matrix)\n");
        return;
    }
    impl_->initByDraw = lightPassFeatures(impl_->canopyPasses.front().second.get()).initByDraw;
    size_ = options.firstSize;
    ok_ = true;
}

PeerPasses::~PeerPasses() = default;

bool PeerPasses::canopyInitByDraw() const { return impl_->initByDraw; }

bool PeerPasses::resize(uint32_t size) {
    for (auto& [configure, pass] : impl_->canopyPasses)
        if (resizeLightMap(pass.get(), size, size) != Result::Success) return false;
    impl_->destroyTargets();
    peers::destroy(impl_->host, impl_->wood);
    size_ = size;
    return !haveLight_ || setLight(direction_);
}

bool PeerPasses::setLight(const glm::dvec3& direction) {
    DirectionalLight light;
    for (int k = 0; k < 3; ++k) light.direction[k] = float(direction[k]);
    for (auto& [configure, pass] : impl_->canopyPasses)
        if (canopy::setLight(pass.get(), light) != Result::Success) return false;
    direction_ = direction;
    haveLight_ = true;
    std::memcpy(worldToLight_, lightMapInfo(impl_->canopyPasses.front().second.get()).worldToLight, sizeof worldToLight_);
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::dvec3& p : impl_->scene.wood) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    if (impl_->scene.wood.empty()) lo = hi = glm::dvec3(0);
    fitOrthographic(direction, lo, hi, worldToWood_);
    woodNs_ = renderWood();
    return woodNs_ >= 0;
}

LookupParams PeerPasses::lookupParams() const {
    // A texel's world size across the light and the depth scale of each matrix (orthographic).
    auto bias = [&](const float m[16]) {
        const double texelWorld = 2.0 / (double(size_) * rowLength(m, 0));
        return float(double(impl_->biasTexels) * texelWorld * rowLength(m, 2));
    };
    return {bias(worldToLight_), bias(worldToWood_), impl_->deepLayerSize, impl_->momentOverestimation};
}

double PeerPasses::render(const MethodSpec& m) {
    Impl& s = *impl_;
    if (m.technique == Technique::WoodOnly) return 0.0;
    if (m.technique == Technique::Canopy) {
        for (auto& [configure, pass] : s.canopyPasses) {
            if (configure != m.configure) continue;
            const ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                      VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
            Result r = Result::Success;
            if (s.host.submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass.get(), cmd, consumer); }) != VK_SUCCESS ||
                r != Result::Success)
                return -1.0;
            double ns = -1.0;
            return readLightPassTiming(pass.get(), &ns) == Result::Success ? ns : -1.0;
        }
        return -1.0;
    }
    Targets& t = s.targetsFor(m, size_);
    if (m.technique == Technique::DeepOpacity) s.bindFirstDepth(t.depth.layerViews[0]);
    // The hash grid: one light texel across (world units); the temporal row's seed is the frame's.
    s.hashCell = float(2.0 / (double(size_) * rowLength(worldToLight_, 0)));
    s.hashSeed = m.technique == Technique::HashedTemporal ? frame_ : 0u;
    const VkResult vr = s.host.submitAndWait([&](VkCommandBuffer cmd) {
        if (t.depth.image) toAttachment(cmd, t.depth);
        if (t.colour.image) toAttachment(cmd, t.colour);
        if (t.zeroth.image) toAttachment(cmd, t.zeroth);
        s.stamps.begin(cmd);
        s.recordPeer(cmd, m, t, worldToLight_, size_);
        s.stamps.end(cmd);
    });
    return vr == VK_SUCCESS ? s.stamps.nanoseconds() : -1.0;
}

double PeerPasses::renderWood() {
    Impl& s = *impl_;
    if (!s.wood.image) s.wood = createLayeredImage(s.host, VK_FORMAT_D32_SFLOAT, size_, size_, 1, kDepthUsage);
    const VkResult vr = s.host.submitAndWait([&](VkCommandBuffer cmd) {
        toAttachment(cmd, s.wood);
        s.stamps.begin(cmd);
        s.beginRendering(cmd, nullptr, &s.wood, size_);
        if (s.woodVertexCount > 0) {
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, s.pipeline("wood"));
            layout::LightPassPush push{};
            push.worldToLight = glm::make_mat4(worldToWood_);
            vkCmdPushConstants(cmd, s.raster.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
            const VkDeviceSize offset = 0;
            vkCmdBindVertexBuffers(cmd, 0, 1, &s.woodVertices.buffer, &offset);
            vkCmdDraw(cmd, s.woodVertexCount, 1, 0, 0);
        }
        vkCmdEndRendering(cmd);
        s.stamps.end(cmd);
        toShaderRead(cmd, s.wood);
    });
    return vr == VK_SUCCESS ? s.stamps.nanoseconds() : -1.0;
}

MethodImages PeerPasses::images(const MethodSpec& m) const {
    MethodImages out;
    if (m.technique == Technique::Canopy) {
        for (auto& [configure, pass] : impl_->canopyPasses)
            if (configure == m.configure) out.canopy = lightMapInfo(pass.get()).view;
        return out;
    }
    auto it = impl_->targets.find(m.name);
    if (it == impl_->targets.end()) return out;
    out.layered = it->second.colour.arrayView;
    out.depth = it->second.depth.image    ? it->second.depth.layerViews[0]
                : it->second.zeroth.image ? it->second.zeroth.layerViews[0]  // moment shadow maps: b0 in the depth slot
                                          : VK_NULL_HANDLE;
    return out;
}

VkImageView PeerPasses::woodView() const { return impl_->wood.image ? impl_->wood.layerViews[0] : VK_NULL_HANDLE; }
VkSampler PeerPasses::sampler() const { return impl_->mapSampler; }

}  // namespace canopy::peers
