// Runtime light-space pass (paper sect. 3.2-3.3): one raster pass of the foliage along the light
// into one colour target per map layer (RGBA32F by default; LightMapEncoding), no depth test. The
// blend unit builds the three maps of the paper in one texture: colour op MIN on (z, 1 - z, z) gives
// Zn = R and Zf = 1 - G; alpha op ADD on the leaf opacity gives the opacity-weighted leaf count
// C = A (encodings in canopy_layouts.h). B is masked off (never written by the leaves, stays 1). The
// stencil encodings keep RG only and count the leaf fragments in a stencil image with one layer per
// cascade (INCREMENT_AND_CLAMP). The map starts empty through the load-op clear or, on CPU devices,
// a first full-map draw with the same shaders specialised (LightMapInit).
//
// This file holds the pass object: its map (one layer per cascade), its pipelines (one per mesh
// vertex format, made on first use) and the rendering of one layer. The frame itself (validation,
// culling, instances, draws) is light_frame.cpp; the fit is light_cascades.cpp; the single-tree
// helper (canopy/single_tree.h) is single_tree.cpp, over the public calls only.
#include <canopy/canopy_layouts.h>
#include <canopy/wind.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#include "light_pass_frag.h"
#include "light_pass_internal.h"
#include "light_pass_vert.h"

namespace canopy {

// The public shading block is canopy_layouts.h's CascadeShading, member for member (shaders read it as is).
static_assert(sizeof(CascadeShadingBlock) == sizeof(layout::CascadeShading));
static_assert(offsetof(CascadeShadingBlock, selection) == offsetof(layout::CascadeShading, selection));
static_assert(offsetof(CascadeShadingBlock, decode) == offsetof(layout::CascadeShading, decode));
static_assert(offsetof(CascadeShadingBlock, local) == offsetof(layout::CascadeShading, local));
static_assert(offsetof(CascadeShadingBlock, localRange) == offsetof(layout::CascadeShading, localRange));
static_assert(kMaxCascades == layout::kMaxLightCascades);
static_assert(uint32_t(LightType::Spot) == layout::kLightSpot && uint32_t(LightType::Point) == layout::kLightPoint);

uint32_t lightLayerCount(LightType type, uint32_t cascadeCount) noexcept {
    return type == LightType::Spot ? 1u : type == LightType::Point ? 6u : cascadeCount;
}

extern const VkImageUsageFlags kLightMapUsage =
    VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
extern const VkImageUsageFlags kCountMapUsage =
    VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;

namespace {
constexpr VkBufferUsageFlags kDefaultsUsage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
constexpr VkBufferUsageFlags kRingUsage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
// The fit keeps one whole texel of margin on each side (see snappedWindow): below this the map
// would be mostly margin.
constexpr uint32_t kMaxFramesInFlight = 8;

VkFormat colourFormatOf(LightMapEncoding encoding) {
    switch (encoding) {
        case LightMapEncoding::Rgba16f: return VK_FORMAT_R16G16B16A16_SFLOAT;
        case LightMapEncoding::Rgba16Unorm: return VK_FORMAT_R16G16B16A16_UNORM;
        case LightMapEncoding::Rg32fStencil: return VK_FORMAT_R32G32_SFLOAT;
        case LightMapEncoding::Rg16UnormStencil: return VK_FORMAT_R16G16_UNORM;
        default: return VK_FORMAT_R32G32B32A32_SFLOAT;
    }
}

const char* encodingName(LightMapEncoding encoding) {
    switch (encoding) {
        case LightMapEncoding::Rgba16f: return "Rgba16f";
        case LightMapEncoding::Rgba16Unorm: return "Rgba16Unorm";
        case LightMapEncoding::Rg32fStencil: return "Rg32fStencil";
        case LightMapEncoding::Rg16UnormStencil: return "Rg16UnormStencil";
        default: return "Rgba32f";
    }
}

bool hasFeatures(const Context* context, VkFormat format, VkFormatFeatureFlags features) {
    VkFormatProperties properties{};
    context->instance.getPhysicalDeviceFormatProperties(context->desc.physicalDevice, format, &properties);
    return (properties.optimalTilingFeatures & features) == features;
}

// The formats an encoding needs on this device: the colour target (blendable, sampled) and, for the
// stencil-counting encodings, the first stencil format that is a depth/stencil attachment and can be sampled.
Result chooseFormats(const Context* context, const char* what, LightMapEncoding encoding, VkFormat* colour, VkFormat* stencil) {
    *colour = colourFormatOf(encoding);
    *stencil = VK_FORMAT_UNDEFINED;
    const VkFormatFeatureFlags colourNeeds = VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT |
                                             VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
    if (!hasFeatures(context, *colour, colourNeeds)) {
        context->message(MessageSeverity::Error,
                         "%s.encoding %s: format %d lacks colour-attachment blend, sampling or transfer-source support", what,
                         encodingName(encoding), int(*colour));
        return Result::Unsupported;
    }
    if (!countsWithStencil(encoding)) return Result::Success;
    const VkFormatFeatureFlags stencilNeeds = VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT |
                                              VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
    for (VkFormat candidate : {VK_FORMAT_S8_UINT, VK_FORMAT_D24_UNORM_S8_UINT, VK_FORMAT_D32_SFLOAT_S8_UINT})
        if (hasFeatures(context, candidate, stencilNeeds)) {
            *stencil = candidate;
            return Result::Success;
        }
    context->message(MessageSeverity::Error,
                     "%s.encoding %s: no stencil format (S8_UINT, D24_UNORM_S8_UINT, D32_SFLOAT_S8_UINT) "
                     "is a sampled depth/stencil attachment on this device",
                     what, encodingName(encoding));
    return Result::Unsupported;
}


Result checkMapSize(const Context* context, const char* what, uint32_t width, uint32_t height) {
    const uint32_t maxSize = std::min(kMaxLightMapSize, context->properties.limits.maxImageDimension2D);
    if (width < kMinLightMapSize || height < kMinLightMapSize || width > maxSize || height > maxSize) {
        context->message(MessageSeverity::Error, "%s: light map size %ux%u is outside %u..%u", what, width, height,
                         kMinLightMapSize, maxSize);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

// The views of `image` other than its own `view`.
void destroyLayerViews(const Context* context, const Image& image, VkImageView* arrayView, VkImageView* layerViews) {
    for (uint32_t layer = 0; layer < kMaxLightLayers; ++layer) {
        VkImageView& view = layerViews[layer];
        if (view && view != image.view) context->vk.vkDestroyImageView(context->device(), view, context->allocator());
        view = VK_NULL_HANDLE;
    }
    if (*arrayView && *arrayView != image.view) context->vk.vkDestroyImageView(context->device(), *arrayView, context->allocator());
    *arrayView = VK_NULL_HANDLE;
}

Result createView(const Context* context, const Image& image, VkFormat format, VkImageAspectFlags aspect, VkImageViewType type,
                  uint32_t firstLayer, uint32_t layers, VkImageView* out) {
    VkImageViewCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    info.image = image.image;
    info.viewType = type;
    info.format = format;
    info.subresourceRange = {aspect, 0, 1, firstLayer, layers};
    const VkResult vr = context->vk.vkCreateImageView(context->device(), &info, context->allocator(), out);
    if (vr != VK_SUCCESS) {
        *out = VK_NULL_HANDLE;
        return vulkanFailure(context, vr, "light map view");
    }
    return Result::Success;
}

}  // namespace

// Barriers on the count image name every aspect of its format (a combined depth/stencil image
// cannot be transitioned one aspect at a time without separateDepthStencilLayouts).
VkImageAspectFlags countBarrierAspect(VkFormat stencilFormat) noexcept {
    return stencilFormat == VK_FORMAT_S8_UINT ? VkImageAspectFlags(VK_IMAGE_ASPECT_STENCIL_BIT)
                                              : VkImageAspectFlags(VK_IMAGE_ASPECT_DEPTH_BIT | VK_IMAGE_ASPECT_STENCIL_BIT);
}

// One image of the map (`layers` layers): a 2D view per layer (attachments, lightMapInfo) and a
// 2D-array view of all (shading of cascades). A single layer's 2D view is the image's own view.
Result createLayeredImage(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers, VkImageUsageFlags usage,
                          VkImageAspectFlags aspect, const char* name, Image* image, VkImageView* arrayView,
                          VkImageView* layerViews) noexcept {
    Result r = createImage(context, format, extent, layers, usage, aspect, name, image);
    if (r != Result::Success) return r;
    if (layers == 1) {
        layerViews[0] = image->view;
        return createView(context, *image, format, aspect, VK_IMAGE_VIEW_TYPE_2D_ARRAY, 0, 1, arrayView);
    }
    *arrayView = image->view;
    for (uint32_t layer = 0; layer < layers && r == Result::Success; ++layer)
        r = createView(context, *image, format, aspect, VK_IMAGE_VIEW_TYPE_2D, layer, 1, &layerViews[layer]);
    return r;
}

namespace {

// The map, one layer per cascade, and for the stencil encodings the count image beside it (its views
// are of the stencil aspect: what a usampler reads and the attachment writes).
Result createLightMap(LightPass* pass, uint32_t width, uint32_t height) {
    pass->mapState = {};
    Result r = createLayeredImage(pass->context, pass->colourFormat, {width, height}, pass->cascadeCount, kLightMapUsage,
                                  VK_IMAGE_ASPECT_COLOR_BIT, "light_pass.light_map", &pass->lightMap, &pass->arrayView,
                                  pass->layerViews);
    if (r == Result::Success && pass->stencilFormat != VK_FORMAT_UNDEFINED)
        r = createLayeredImage(pass->context, pass->stencilFormat, {width, height}, pass->cascadeCount, kCountMapUsage,
                               VK_IMAGE_ASPECT_STENCIL_BIT, "light_pass.count_stencil", &pass->countMap, &pass->countArrayView,
                               pass->countLayerViews);
    return r;
}

void destroyLightMap(LightPass* pass) {
    destroyLayerViews(pass->context, pass->lightMap, &pass->arrayView, pass->layerViews);
    destroyImage(pass->context, &pass->lightMap);
    destroyLayerViews(pass->context, pass->countMap, &pass->countArrayView, pass->countLayerViews);
    destroyImage(pass->context, &pass->countMap);
}

// One light-pass pipeline: the mesh's vertex input, the pass's target and blend state.
// The stencil encodings count fragments: there the weight is not compiled in (A is not written).
Result createMapPipeline(const LightPass* pass, const MeshVertexFormat& format, bool initDraw, VkPipeline* out) {
    const bool stencil = pass->stencilFormat != VK_FORMAT_UNDEFINED;
    const uint32_t specValues[7] = {format.alphaMasks ? VK_TRUE : VK_FALSE,
                                    format.countWeighting && !stencil ? VK_TRUE : VK_FALSE, initDraw ? VK_TRUE : VK_FALSE,
                                    format.wind ? VK_TRUE : VK_FALSE, uint32_t(pass->encoding),
                                    format.leafGrowth ? VK_TRUE : VK_FALSE, uint32_t(pass->lightType)};
    const VkSpecializationMapEntry specEntries[7] = {{layout::kSpecUseAlphaMask, 0, sizeof(VkBool32)},
                                                     {layout::kSpecCountWeighting, 4, sizeof(VkBool32)},
                                                     {layout::kSpecLightMapInitDraw, 8, sizeof(VkBool32)},
                                                     {layout::kSpecWind, 12, sizeof(VkBool32)},
                                                     {layout::kSpecLightMapEncoding, 16, sizeof(uint32_t)},
                                                     {layout::kSpecLeafGrowth, 20, sizeof(VkBool32)},
                                                     {layout::kSpecLightType, 24, sizeof(uint32_t)}};
    const VkSpecializationInfo spec{7, specEntries, sizeof specValues, specValues};

    VkVertexInputBindingDescription bindings[layout::kLightPassVertexBindings];
    VkVertexInputAttributeDescription attributes[kLightPassAttributes];
    lightPassVertexInput(format, bindings, attributes);
    RasterPipelineDesc desc;
    desc.name = initDraw ? "light map initialising pipeline" : "light pass pipeline";
    desc.layout = pass->pipelineLayout;
    desc.vertexShader = pass->vertexModule;
    desc.fragmentShader = pass->fragmentModule;
    desc.specialization = &spec;
    desc.attributes = attributes;
    desc.bindings = bindings;
    desc.dynamicVertexStride = true;
    desc.colorFormat = pass->colourFormat;
    desc.stencilFormat = pass->stencilFormat;  // the initialising draw leaves the stencil to its load-op clear
    if (initDraw) {
        // The initialising draw: same shaders specialised, no blending, every channel written.
        desc.blend.colorWriteMask =
            VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
        return createRasterPipeline(pass->context, desc, out);
    }
    // MIN ignores the factors; ADD with ONE/ONE sums the opacities.
    desc.blend.blendEnable = VK_TRUE;
    desc.blend.srcColorBlendFactor = VK_BLEND_FACTOR_ONE;
    desc.blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE;
    desc.blend.colorBlendOp = VK_BLEND_OP_MIN;
    desc.blend.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    desc.blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    desc.blend.alphaBlendOp = VK_BLEND_OP_ADD;
    // B is not written: it carries nothing (it stays at its initial value 1), and on lavapipe the
    // blend cost grows with the channels written -- skipping it made the pass ~19% faster
    // (canopy_bench_light --variants, docs/lighting.md). The stencil encodings have no A: every leaf
    // fragment increments its texel's stencil instead (clamped at 255, no test).
    desc.blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | (stencil ? 0 : VK_COLOR_COMPONENT_A_BIT);
    desc.stencilIncrement = stencil;
    return createRasterPipeline(pass->context, desc, out);
}

// Everything but pipelines for meshes: map, sampler, layouts, shader modules, the initialising
// pipeline, timestamps, the constant stream and the instance ring.
Result createPassObjects(LightPass* pass, uint32_t width, uint32_t height) {
    Context* context = pass->context;
    Result r = createLightMap(pass, width, height);
    if (r == Result::Success) {
        VkSamplerCreateInfo info{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
        info.magFilter = info.minFilter = VK_FILTER_NEAREST;
        info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
        info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
        const VkResult vr = context->vk.vkCreateSampler(context->device(), &info, context->allocator(), &pass->lightMapSampler);
        if (vr != VK_SUCCESS) {
            pass->lightMapSampler = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "light map sampler");
        }
    }
    if (r == Result::Success) {
        // Identical to every mesh's mask set layout (compatible: sets made from either bind to this layout).
        const VkDescriptorSetLayoutBinding binding{layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                                   VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
        VkDescriptorSetLayoutCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        info.bindingCount = 1;
        info.pBindings = &binding;
        const VkResult vr = context->vk.vkCreateDescriptorSetLayout(context->device(), &info, context->allocator(), &pass->setLayout);
        if (vr != VK_SUCCESS) {
            pass->setLayout = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "light pass descriptor set layout");
        }
    }
    if (r == Result::Success)
        r = createPipelineLayout(context, pass->setLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                                 sizeof(layout::LightPassPush), "light pass pipeline layout", &pass->pipelineLayout);
    if (r == Result::Success) r = createShaderModule(context, light_pass_vert, "light_pass.vert", &pass->vertexModule);
    if (r == Result::Success) r = createShaderModule(context, light_pass_frag, "light_pass.frag", &pass->fragmentModule);
    if (r == Result::Success && pass->initByDraw) r = createMapPipeline(pass, MeshVertexFormat{}, true, &pass->initPipeline);
    if (r == Result::Success) {
        VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        info.queryType = VK_QUERY_TYPE_TIMESTAMP;
        info.queryCount = 2;
        const VkResult vr = context->vk.vkCreateQueryPool(context->device(), &info, context->allocator(), &pass->queryPool);
        if (vr != VK_SUCCESS) {
            pass->queryPool = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "light pass timestamp query pool");
        }
    }
    if (r == Result::Success)
        r = createBuffer(context, layout::kDefaultsBytes, kDefaultsUsage, MemoryKind::HostUpload, "light_pass.vertex_defaults",
                         &pass->defaults);
    if (r == Result::Success) {
        float values[layout::kDefaultsBytes / 4] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0};  // identity rows, texcoord (0, 0)
        const uint32_t noMask = layout::kMaskNone;
        std::memcpy(&values[layout::kDefaultsOffsetMaskLayer / 4], &noMask, 4);
        values[layout::kDefaultsOffsetOpacity / 4] = 1.f;
        std::memcpy(pass->defaults.mapped, values, sizeof values);
    }
    const VkDeviceSize ringBytes =
        VkDeviceSize(pass->maxInstances) * pass->cascadeCount * pass->framesInFlight * layout::kInstanceStride;
    if (r == Result::Success && ringBytes > 0)
        r = createBuffer(context, ringBytes, kRingUsage, MemoryKind::HostUpload, "light_pass.instance_ring", &pass->ring);
    if (r == Result::Success && pass->maxInstances > 0) {
        // Each CPU instance's box in the light basis, computed once per record (validation) and
        // used by the fit and every cascade's culling.
        pass->instanceBoxes = static_cast<StoredLightBox*>(
            hostAllocate(context, sizeof(StoredLightBox) * pass->maxInstances, alignof(StoredLightBox)));
        if (!pass->instanceBoxes) {
            context->message(MessageSeverity::Error, "createInstancedLightPass: out of host memory for %u instance boxes",
                             pass->maxInstances);
            r = Result::OutOfHostMemory;
        }
    }
    return r;
}

// Auto: lavapipe clears 1-, 2- and 4-byte texels with a fill and wider ones one memcpy per texel
// (docs/lighting.md, "Initialising the map"): only the wide targets are initialised by a draw.
bool resolveInitByDraw(const Context* context, LightMapInit init, LightMapEncoding encoding) {
    const bool wideTexel = colourFormatOf(encoding) != VK_FORMAT_R16G16_UNORM;
    return init == LightMapInit::Draw ||
           (init == LightMapInit::Auto && wideTexel && context->properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
}

// The options both descriptions share: init, fit and encoding values.
Result checkInitFitEncoding(const Context* context, const char* what, LightMapInit init, LightMapFit fit,
                            LightMapEncoding encoding) {
    if (uint32_t(encoding) > uint32_t(LightMapEncoding::Rg16UnormStencil)) {
        context->message(MessageSeverity::Error, "%s.encoding %u is not a LightMapEncoding value", what, uint32_t(encoding));
        return Result::InvalidArgument;
    }
    if (uint32_t(fit) > uint32_t(LightMapFit::Foliage)) {
        context->message(MessageSeverity::Error, "%s.fit %u is not a LightMapFit value", what, uint32_t(fit));
        return Result::InvalidArgument;
    }
    if (uint32_t(init) > uint32_t(LightMapInit::Draw)) {
        context->message(MessageSeverity::Error, "%s.init %u is not a LightMapInit value", what, uint32_t(init));
        return Result::InvalidArgument;
    }
    return Result::Success;
}

Result checkDesc(const Context* context, const InstancedLightPassDesc& desc) {
    Result r = checkMapSize(context, "InstancedLightPassDesc", desc.width, desc.height);
    if (r != Result::Success) return r;
    if (uint32_t(desc.lightType) > uint32_t(LightType::Point)) {
        context->message(MessageSeverity::Error,
                         "InstancedLightPassDesc.lightType %u is not a LightType value (Directional 0, Spot 1, Point 2)",
                         uint32_t(desc.lightType));
        return Result::InvalidArgument;
    }
    const uint32_t layers = lightLayerCount(desc.lightType, desc.cascadeCount);
    if (desc.lightType == LightType::Directional && (desc.cascadeCount < 1 || desc.cascadeCount > kMaxCascades)) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.cascadeCount %u is outside 1..%u", desc.cascadeCount,
                         kMaxCascades);
        return Result::InvalidArgument;
    }
    if (layers > context->properties.limits.maxImageArrayLayers) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc: %u map layers exceed the device's maxImageArrayLayers %u",
                         layers, context->properties.limits.maxImageArrayLayers);
        return Result::Unsupported;
    }
    if (desc.framesInFlight < 1 || desc.framesInFlight > kMaxFramesInFlight) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.framesInFlight %u is outside 1..%u", desc.framesInFlight,
                         kMaxFramesInFlight);
        return Result::InvalidArgument;
    }
    // The ring must stay addressable and below what a host-visible heap can give (1 GiB is far above any forest).
    const uint64_t ringBytes = uint64_t(desc.maxInstances) * layers * desc.framesInFlight * layout::kInstanceStride;
    if (ringBytes > (1ull << 30)) {
        context->message(MessageSeverity::Error,
                         "InstancedLightPassDesc.maxInstances %u: the instance ring (%llu bytes) would exceed 1 GiB", desc.maxInstances,
                         static_cast<unsigned long long>(ringBytes));
        return Result::InvalidArgument;
    }
    if (!(desc.cascadeBlendBand >= 0.f && desc.cascadeBlendBand <= 0.5f)) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.cascadeBlendBand must be in [0, 0.5]");
        return Result::InvalidArgument;
    }
    r = checkInitFitEncoding(context, "InstancedLightPassDesc", desc.init, desc.fit, desc.encoding);
    return r == Result::Success ? checkSelfShadowDesc(context, desc) : r;
}

Result addPassEntries(Context* context, const char* what, LightMapEncoding encoding, uint32_t width, uint32_t height,
                      uint32_t layers, VkDeviceSize ringBytes, MemoryReport* report) {
    VkFormat colour = VK_FORMAT_UNDEFINED, stencil = VK_FORMAT_UNDEFINED;
    const Result r = chooseFormats(context, what, encoding, &colour, &stencil);
    if (r != Result::Success) return r;
    addMemoryEntry(report, "light_pass.light_map", imageMemorySize(context, colour, {width, height}, layers, kLightMapUsage), false);
    if (stencil != VK_FORMAT_UNDEFINED)
        addMemoryEntry(report, "light_pass.count_stencil", imageMemorySize(context, stencil, {width, height}, layers, kCountMapUsage),
                       false);
    addMemoryEntry(report, "light_pass.vertex_defaults", bufferMemorySize(context, layout::kDefaultsBytes, kDefaultsUsage), true);
    if (ringBytes > 0) addMemoryEntry(report, "light_pass.instance_ring", bufferMemorySize(context, ringBytes, kRingUsage), true);
    return Result::Success;
}

// The creation: the argument and description checks, the object, `build` (its resources), and on
// any failure the object destroyed again (nothing returned, nothing leaked).
template <class Build>
Result createPass(Context* context, const InstancedLightPassDesc& desc, const char* what, LightPass** outPass, Build&& build) {
    if (!outPass) return Result::InvalidArgument;
    *outPass = nullptr;
    if (!context) return Result::InvalidArgument;
    Result r = checkDesc(context, desc);
    if (r != Result::Success) return r;
    LightPass* pass = hostNewReported<LightPass>(context, what);
    if (!pass) return Result::OutOfHostMemory;
    pass->context = context;
    pass->initByDraw = resolveInitByDraw(context, desc.init, desc.encoding);
    pass->encoding = desc.encoding;
    pass->fit = desc.fit;
    // Rgba16Unorm stores W / 255; the stencil encodings' scale is the foliage's mean opacity (per frame).
    pass->countScale = desc.encoding == LightMapEncoding::Rgba16Unorm ? layout::kLightMapUnormCountRange : 1.f;
    r = chooseFormats(context, "InstancedLightPassDesc", desc.encoding, &pass->colourFormat, &pass->stencilFormat);
    if (r == Result::Success) r = build(pass);
    if (r != Result::Success) {
        destroyLightPass(pass);
        return r;
    }
    *outPass = pass;
    return Result::Success;
}

}  // namespace

Result lightPassPipeline(LightPass* pass, const MeshVertexFormat& format, VkPipeline* out) noexcept {
    for (uint32_t i = 0; i < pass->pipelineCount; ++i)
        if (pass->pipelines[i].format == format) {
            *out = pass->pipelines[i].pipeline;
            return Result::Success;
        }
    if (pass->pipelineCount == kMaxLightPassPipelines) {
        pass->context->message(MessageSeverity::Error,
                               "light pass: more than %u vertex-format/feature combinations of foliage meshes in one pass",
                               kMaxLightPassPipelines);
        return Result::Unsupported;
    }
    const Result r = createMapPipeline(pass, format, false, out);
    if (r != Result::Success) return r;
    pass->pipelines[pass->pipelineCount++] = {format, *out};
    return Result::Success;
}

void beginMapRendering(LightPass* pass, VkCommandBuffer cmd, uint32_t layer, bool canDrawInit) noexcept {
    beginRenderingInto(pass, cmd, pass->layerViews[layer], pass->countLayerViews[layer], pass->lightMap.extent, canDrawInit);
}

void beginRenderingInto(LightPass* pass, VkCommandBuffer cmd, VkImageView colour, VkImageView count, VkExtent2D extent,
                        bool canDrawInit) noexcept {
    const auto& vk = pass->context->vk;
    const bool initByDraw = pass->initByDraw && canDrawInit;
    VkRenderingAttachmentInfo attachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    attachment.imageView = colour;
    attachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    // Every texel starts empty: Zn = 1 > Zf = 1 - 1 = 0, count 0 (canopy_layouts.h). Either the load
    // op clears, or the first draw below writes it over the whole map (LightMapInit).
    attachment.loadOp = initByDraw ? VK_ATTACHMENT_LOAD_OP_DONT_CARE : VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    attachment.clearValue.color = {{1.f, 1.f, 1.f, 0.f}};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, extent};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &attachment;
    // Stencil encodings: the layer's count starts at 0 by its load op (1-byte texels: cheap to clear everywhere).
    VkRenderingAttachmentInfo stencil{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    stencil.imageView = count;
    stencil.imageLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    stencil.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    stencil.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    stencil.clearValue.depthStencil = {1.f, 0u};
    if (count) rendering.pStencilAttachment = &stencil;
    vk.vkCmdBeginRendering(cmd, &rendering);

    const VkViewport viewport{0.f, 0.f, float(extent.width), float(extent.height), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, extent};
    vk.vkCmdSetViewport(cmd, 0, 1, &viewport);
    vk.vkCmdSetScissor(cmd, 0, 1, &scissor);
    if (initByDraw) {
        // Blending happens in primitive order within the pass: the leaves see the initialised texels.
        VkBuffer buffers[layout::kLightPassVertexBindings];
        for (VkBuffer& buffer : buffers) buffer = pass->defaults.buffer;
        const VkDeviceSize zeros[layout::kLightPassVertexBindings] = {};
        vk.vkCmdBindVertexBuffers2(cmd, 0, layout::kLightPassVertexBindings, buffers, zeros, nullptr, zeros);
        vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->initPipeline);
        vk.vkCmdDraw(cmd, 3, 1, 0, 0);
    }
}

void endMapRendering(LightPass* pass, VkCommandBuffer cmd) noexcept { pass->context->vk.vkCmdEndRendering(cmd); }

bool countsWithStencil(LightMapEncoding encoding) noexcept {
    return encoding == LightMapEncoding::Rg32fStencil || encoding == LightMapEncoding::Rg16UnormStencil;
}

void mapBarriers(const LightPass* pass, VkCommandBuffer cmd, const ImageState& colourFrom, const ImageState& stencilFrom,
                 const ImageState& colourTo, const ImageState& stencilTo) noexcept {
    imageBarrier(pass->context, cmd, pass->lightMap.image, VK_IMAGE_ASPECT_COLOR_BIT, colourFrom.layout, colourTo.layout,
                 colourFrom.stage, colourFrom.access, colourTo.stage, colourTo.access);
    if (pass->countMap.image)
        imageBarrier(pass->context, cmd, pass->countMap.image, countBarrierAspect(pass->stencilFormat), stencilFrom.layout,
                     stencilTo.layout, stencilFrom.stage, stencilFrom.access, stencilTo.stage, stencilTo.access);
}

// ---- the instanced pass ----

Result queryInstancedLightPassMemory(Context* context, const InstancedLightPassDesc& desc, MemoryReport* outReport) noexcept {
    if (!context || !outReport) return Result::InvalidArgument;
    *outReport = {};
    const Result r = checkDesc(context, desc);
    if (r != Result::Success) return r;
    const uint32_t layers = lightLayerCount(desc.lightType, desc.cascadeCount);
    const VkDeviceSize ringBytes = VkDeviceSize(desc.maxInstances) * layers * desc.framesInFlight * layout::kInstanceStride;
    const Result entries =
        addPassEntries(context, "InstancedLightPassDesc", desc.encoding, desc.width, desc.height, layers, ringBytes, outReport);
    if (entries != Result::Success) return entries;
    VkFormat colour = VK_FORMAT_UNDEFINED, stencil = VK_FORMAT_UNDEFINED;
    chooseFormats(context, "InstancedLightPassDesc", desc.encoding, &colour, &stencil);  // succeeded in addPassEntries
    addSelfShadowEntries(context, desc, colour, stencil, outReport);
    outReport->bytesPerInstance = VkDeviceSize(layers) * desc.framesInFlight * layout::kInstanceStride;
    return Result::Success;
}

Result createInstancedLightPass(Context* context, const InstancedLightPassDesc& desc, LightPass** outPass) noexcept {
    return createPass(context, desc, "createInstancedLightPass", outPass, [&](LightPass* pass) {
        pass->cascadeCount = lightLayerCount(desc.lightType, desc.cascadeCount);
        pass->maxInstances = desc.maxInstances;
        pass->framesInFlight = desc.framesInFlight;
        pass->blendBand = desc.cascadeBlendBand;
        pass->lightType = desc.lightType;
        const Result r = createPassObjects(pass, desc.width, desc.height);
        return r == Result::Success ? createSelfShadowMaps(pass, desc) : r;
    });
}

Result prepareLightPassMesh(LightPass* pass, const FoliageMesh* mesh) noexcept {
    if (!pass || !mesh) return Result::InvalidArgument;
    VkPipeline pipeline = VK_NULL_HANDLE;
    return lightPassPipeline(pass, mesh->format, &pipeline);
}

Result recordLightPassFrame(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame) noexcept {
    if (!pass || !cmd) return Result::InvalidArgument;
    return recordFrame(pass, cmd, frame, "recordLightPassFrame");
}

Result fitLightPassFrame(LightPass* pass, const LightPassFrame& frame) noexcept {
    if (!pass) return Result::InvalidArgument;
    return fitLightPassFrame(pass, frame, "fitLightPassFrame");
}

LightCascadesInfo lightCascadesInfo(const LightPass* pass) noexcept {
    LightCascadesInfo info{};
    if (!pass) return info;
    info.image = pass->lightMap.image;
    info.arrayView = pass->arrayView;
    info.sampler = pass->lightMapSampler;
    info.layout = pass->mapState.layout;
    info.extent = pass->lightMap.extent;
    info.cascadeCount = pass->cascadeCount;
    info.encoding = pass->encoding;
    info.format = pass->colourFormat;
    info.countScale = pass->countScale;
    info.countImage = pass->countMap.image;
    info.countArrayView = pass->countArrayView;
    info.countFormat = pass->stencilFormat;
    std::memcpy(info.layerViews, pass->layerViews, sizeof info.layerViews);
    std::memcpy(info.countLayerViews, pass->countLayerViews, sizeof info.countLayerViews);
    info.shading.decode[0] = pass->countScale;
    info.shading.decode[1] = float(uint32_t(pass->encoding));
    // Every layer is listed (a point light's six faces); the shading block does not need a point
    // light's face matrices (the face follows from the direction), so its stay zero.
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
        info.cascades[c] = pass->cascades[c];
        if (pass->lightType != LightType::Point && c < kMaxCascades)
            std::memcpy(info.shading.worldToLight[c], pass->cascades[c].worldToLight, sizeof info.shading.worldToLight[c]);
    }
    // Lookups stay two texels inside a layer's window: the fit keeps at least one texel of margin.
    info.shading.selection[0] = float(pass->cascadeCount);
    info.shading.selection[1] = pass->blendBand;
    info.shading.selection[2] = 4.f / float(std::min(pass->lightMap.extent.width, pass->lightMap.extent.height));
    info.shading.selection[3] = float(uint32_t(pass->lightType));
    if (pass->lightType != LightType::Directional) {
        const LightDesc& light = pass->localLight;
        for (int k = 0; k < 3; ++k) info.shading.local[k] = light.position[k];
        info.shading.local[3] = light.nearDistance;  // resolved by the record
        info.shading.localRange[0] = light.range > light.nearDistance ? 1.f / (light.range - light.nearDistance) : 0.f;
        info.shading.localRange[1] = light.range;
        const bool spot = pass->lightType == LightType::Spot;
        info.shading.localRange[2] = spot ? std::cos(light.outerConeDegrees * float(M_PI / 180.0)) : -1.f;
        info.shading.localRange[3] = spot ? std::cos(light.innerConeDegrees * float(M_PI / 180.0)) : -1.f;
    }
    std::memcpy(info.lightDirection, pass->lightDirection, sizeof info.lightDirection);
    selfShadowInfo(pass, &info);
    return info;
}

Result readLightPassTiming(const LightPass* pass, double* outNs) noexcept {
    if (!pass || !outNs) return Result::InvalidArgument;
    const Context* context = pass->context;
    if (!pass->timingRecorded) {
        context->message(MessageSeverity::Error, "readLightPassTiming: no light pass has been recorded yet");
        return Result::NotReady;
    }
    uint64_t stamps[2] = {};
    const VkResult vr = context->vk.vkGetQueryPoolResults(context->device(), pass->queryPool, 0, 2, sizeof stamps, stamps,
                                                          sizeof stamps[0], VK_QUERY_RESULT_64_BIT);
    if (vr == VK_NOT_READY) return Result::NotReady;
    if (vr != VK_SUCCESS) return vulkanFailure(context, vr, "vkGetQueryPoolResults (light pass timing)");
    const uint64_t mask = context->timestampValidBits >= 64 ? ~0ull : ((1ull << context->timestampValidBits) - 1);
    const uint64_t ticks = ((stamps[1] & mask) - (stamps[0] & mask)) & mask;
    *outNs = double(ticks) * double(context->timestampPeriodNs);
    return Result::Success;
}

uint64_t lightPassRasterCount(const LightPass* pass) noexcept { return pass ? pass->rasterCount : 0; }

LightPassFeatures lightPassFeatures(const LightPass* pass) noexcept {
    if (!pass) return {false, false, false, false};
    LightPassFeatures features{false, false, pass->initByDraw, pass->lastRecordWind};
    for (uint32_t i = 0; i < pass->pipelineCount; ++i) {
        // The stencil encodings count fragments: their pipelines never fetch the weight.
        features.countWeighting |= pass->pipelines[i].format.countWeighting && !countsWithStencil(pass->encoding);
        features.alphaMasks |= pass->pipelines[i].format.alphaMasks;
    }
    return features;
}

// Everything a pass owns but the pass object itself.
static void destroyPassObjects(LightPass* pass) noexcept {
    const Context* context = pass->context;
    const VkDevice device = context->device();
    const auto& vk = context->vk;
    if (pass->queryPool) vk.vkDestroyQueryPool(device, pass->queryPool, context->allocator());
    for (uint32_t i = 0; i < pass->pipelineCount; ++i) vk.vkDestroyPipeline(device, pass->pipelines[i].pipeline, context->allocator());
    if (pass->initPipeline) vk.vkDestroyPipeline(device, pass->initPipeline, context->allocator());
    if (pass->vertexModule) vk.vkDestroyShaderModule(device, pass->vertexModule, context->allocator());
    if (pass->fragmentModule) vk.vkDestroyShaderModule(device, pass->fragmentModule, context->allocator());
    if (pass->pipelineLayout) vk.vkDestroyPipelineLayout(device, pass->pipelineLayout, context->allocator());
    if (pass->setLayout) vk.vkDestroyDescriptorSetLayout(device, pass->setLayout, context->allocator());
    if (pass->lightMapSampler) vk.vkDestroySampler(device, pass->lightMapSampler, context->allocator());
    destroyLightMap(pass);
    destroySelfShadowMaps(pass);
    destroyBuffer(context, &pass->defaults);
    destroyBuffer(context, &pass->ring);
    hostFree(context, pass->instanceBoxes);
}

void destroyLightPass(LightPass* pass) noexcept {
    if (!pass) return;
    destroyPassObjects(pass);
    hostDelete(pass->context, pass);
}

}  // namespace canopy
