// Runtime light-space pass (paper sect. 3.2-3.3): one raster pass of the foliage along the light
// into one RGBA32F target, no depth buffer. The blend unit builds the three maps of the paper in
// one texture: colour op MIN on (z, 1 - z, z) gives Zn = R and Zf = 1 - G; alpha op ADD on the leaf
// opacity gives the opacity-weighted leaf count C = A (encoding in canopy_layouts.h). B is masked
// off (never written by the leaves, stays 1). The map starts empty through the load-op clear or,
// on CPU devices, a first full-map draw with the same shaders specialised (LightMapInit).
//
// The light projection is orthographic, fitted to the foliage (its bounds' corners, or a
// conservative outline of its vertices: LightMapFit) and snapped to texels: the light basis depends
// only on the light direction, the texel size only on the fit points' extent in that basis
// (quantised, see quantiseTexelSize) and the window origin is a whole number of texels.
// Nothing about the camera enters, so a static tree keeps its texel grid while the camera moves,
// and a tree translated by a fraction of a texel moves its grid by whole texels only.
#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "context_internal.h"
#include "light_pass_frag.h"
#include "light_pass_vert.h"

namespace canopy {

// A conservative outline of the foliage for the Foliage fit (LightMapFit): over a kOutlineGrid^2 grid
// of columns across y and z (spanning the bounds), the least and greatest x of the foliage vertices
// in each column. Every vertex lies in the box [xMin, xMax] x cell of its column, and over one
// column a linear function peaks at one of the column's ends, so the corners of those boxes bound
// every projection of the foliage: its extent along any axis is the corners' extent, at most one
// cell (1/64 of the bounds across the column axis) wider than the vertices' own.
constexpr uint32_t kOutlineGrid = 64;
struct FoliageOutline {
    double origin[3] = {}, cell[3] = {};  // grid origin and cell size (y, z are used)
    float xMin[kOutlineGrid * kOutlineGrid];
    float xMax[kOutlineGrid * kOutlineGrid];
};

struct LightPass {
    Context* context = nullptr;
    GeometryBuffers geometry;
    Image lightMap;
    VkSampler lightMapSampler = VK_NULL_HANDLE;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkDescriptorPool descriptorPool = VK_NULL_HANDLE;
    VkDescriptorSet descriptorSet = VK_NULL_HANDLE;
    VkPipelineLayout pipelineLayout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VkPipeline initPipeline = VK_NULL_HANDLE;  // the map-initialising draw (kSpecLightMapInitDraw)
    VkQueryPool queryPool = VK_NULL_HANDLE;
    float maskCutoff = 0.5f;

    bool lightSet = false;
    float lightDirection[3] = {0.f, -1.f, 0.f};
    float worldToLight[16] = {};

    ImageState mapState{};     // where the light map is now (UNDEFINED until the first record)
    bool timingRecorded = false;

    bool countWeighting = true;  // spec constant kSpecCountWeighting (+ the opacity vertex input)
    bool initByDraw = false;     // LightMapInit resolved: initPipeline exists and the load op is DONT_CARE
    bool mapStale = true;        // the next record must rasterise (docs/features.md: light-map reuse)
    bool reuseUnchangedMap = false;
    uint64_t rasterCount = 0;
    LightMapFit fit = LightMapFit::Bounds;
    FoliageOutline outline;  // filled for LightMapFit::Foliage

    // The encoding (LightMapEncoding, canopy_layouts.h): the colour target's format and, for
    // Rg32fStencil, the stencil image that counts the leaves.
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;
    VkFormat colourFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
    VkFormat stencilFormat = VK_FORMAT_UNDEFINED;
    Image countMap;           // Rg32fStencil only
    float countScale = 1.f;   // LightMapInfo::countScale
};

namespace {

constexpr VkImageUsageFlags kLightMapUsage =
    VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
constexpr VkImageUsageFlags kCountMapUsage =
    VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;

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

// The stencil-counting encodings (the count is the stencil, not the colour target's A).
bool countsWithStencil(LightMapEncoding encoding) {
    return encoding == LightMapEncoding::Rg32fStencil || encoding == LightMapEncoding::Rg16UnormStencil;
}

// The formats an encoding needs on this device: the colour target (blendable, sampled) and, for the
// stencil-counting encodings, the first stencil format that is a depth/stencil attachment and can be sampled.
Result chooseFormats(const Context* context, LightMapEncoding encoding, VkFormat* colour, VkFormat* stencil) {
    *colour = colourFormatOf(encoding);
    *stencil = VK_FORMAT_UNDEFINED;
    const VkFormatFeatureFlags colourNeeds = VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT |
                                             VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
    if (!hasFeatures(context, *colour, colourNeeds)) {
        context->message(MessageSeverity::Error,
                         "LightPassDesc.encoding %s: format %d lacks colour-attachment blend, sampling or transfer-source support",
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
                     "LightPassDesc.encoding %s: no stencil format (S8_UINT, D24_UNORM_S8_UINT, D32_SFLOAT_S8_UINT) "
                     "is a sampled depth/stencil attachment on this device",
                     encodingName(encoding));
    return Result::Unsupported;
}

// Barriers on the count image name every aspect of its format (a combined depth/stencil image
// cannot be transitioned one aspect at a time without separateDepthStencilLayouts).
VkImageAspectFlags countBarrierAspect(VkFormat stencilFormat) {
    return stencilFormat == VK_FORMAT_S8_UINT ? VkImageAspectFlags(VK_IMAGE_ASPECT_STENCIL_BIT)
                                              : VkImageAspectFlags(VK_IMAGE_ASPECT_DEPTH_BIT | VK_IMAGE_ASPECT_STENCIL_BIT);
}
// The fit keeps one whole texel of margin on each side (see fitLightProjection): below this the
// map would be mostly margin.
constexpr uint32_t kMinMapSize = 8;

Result checkMapSize(const Context* context, const char* what, uint32_t width, uint32_t height) {
    const uint32_t maxSize = context->properties.limits.maxImageDimension2D;
    if (width < kMinMapSize || height < kMinMapSize || width > maxSize || height > maxSize) {
        context->message(MessageSeverity::Error, "%s: light map size %ux%u is outside %u..%u", what, width, height,
                         kMinMapSize, maxSize);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

// Rounds a texel size up to 7 significant bits (<= 1/64 relative waste). Texel sizes computed from
// the bounds of the same foliage at a different place differ in their last bits; rounding makes
// them identical so the snapped grid is the same lattice.
double quantiseTexelSize(double size) {
    int exponent = 0;
    const double mantissa = std::frexp(size, &exponent);  // [0.5, 1)
    return std::ldexp(std::ceil(mantissa * 128.0) / 128.0, exponent);
}

// The points the projection is fitted to: the 8 corners of the bounds (LightMapFit::Bounds) or the
// corners of the outline's column boxes (LightMapFit::Foliage).
template <class Visit>
void forEachFitPoint(const LightPass* pass, Visit&& visit) {
    const float* lo = pass->geometry.boundsMin;
    const float* hi = pass->geometry.boundsMax;
    if (pass->fit == LightMapFit::Bounds) {
        for (int corner = 0; corner < 8; ++corner)
            visit(glm::dvec3(corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1], corner & 4 ? hi[2] : lo[2]));
        return;
    }
    const FoliageOutline& o = pass->outline;
    for (uint32_t k = 0; k < kOutlineGrid; ++k)
        for (uint32_t j = 0; j < kOutlineGrid; ++j) {
            const uint32_t column = k * kOutlineGrid + j;
            if (!(o.xMin[column] <= o.xMax[column])) continue;  // empty
            const double y0 = o.origin[1] + o.cell[1] * j, z0 = o.origin[2] + o.cell[2] * k;
            for (int corner = 0; corner < 8; ++corner)
                visit(glm::dvec3(corner & 1 ? o.xMax[column] : o.xMin[column], y0 + (corner & 2 ? o.cell[1] : 0.0),
                                 z0 + (corner & 4 ? o.cell[2] : 0.0)));
        }
}

// Fills the outline from the triangles the pass draws (every vertex a leaf, as geometry_upload keeps
// them; the geometry is already validated).
void buildOutline(const GeometryDesc& g, const float boundsMin[3], const float boundsMax[3], FoliageOutline* o) {
    for (int k = 0; k < 3; ++k) {
        o->origin[k] = boundsMin[k];
        // The cell reaches a hair past the bounds so the last vertex falls inside the last cell.
        o->cell[k] = std::max((double(boundsMax[k]) - boundsMin[k]) * (1.0 + 1e-9) / kOutlineGrid, 1e-30);
    }
    std::fill(std::begin(o->xMin), std::end(o->xMin), INFINITY);
    std::fill(std::begin(o->xMax), std::end(o->xMax), -INFINITY);
    auto cellOf = [&](double v, int axis) {
        return uint32_t(std::clamp((v - o->origin[axis]) / o->cell[axis], 0.0, double(kOutlineGrid - 1)));
    };
    for (uint32_t t = 0; t + 2 < g.indexCount; t += 3) {
        if (g.leafIds[g.indices[t]] == 0 || g.leafIds[g.indices[t + 1]] == 0 || g.leafIds[g.indices[t + 2]] == 0) continue;
        for (int k = 0; k < 3; ++k) {
            const float* p = g.positions + 3 * g.indices[t + k];
            const uint32_t column = cellOf(p[2], 2) * kOutlineGrid + cellOf(p[1], 1);
            o->xMin[column] = std::min(o->xMin[column], p[0]);
            o->xMax[column] = std::max(o->xMax[column], p[0]);
        }
    }
}

// World -> light clip (x, y in [-1, 1], z in [0, 1]) for a light travelling along `direction`
// (unit length), fitted to the pass's fit points. Double precision throughout; returns false when
// the result is not finite.
bool fitLightProjection(const LightPass* pass, const glm::dvec3& direction, uint32_t width, uint32_t height,
                        float out[16]) {
    // A basis that depends on the direction only: any other input (camera, time) would move the grid.
    const glm::dvec3 helper = std::abs(direction.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 axisX = glm::normalize(glm::cross(helper, direction));
    const glm::dvec3 axisY = glm::cross(direction, axisX);

    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    forEachFitPoint(pass, [&](const glm::dvec3& p) {
        const glm::dvec3 l(glm::dot(p, axisX), glm::dot(p, axisY), glm::dot(p, direction));
        lo = glm::min(lo, l);
        hi = glm::max(hi, l);
    });
    const glm::dvec3 span = hi - lo;
    const double largest = std::max({span.x, span.y, span.z});
    // A flat or point-like set must still give a finite, invertible matrix.
    const double floorSize = std::max(largest * 1e-6, 1e-20);

    // Width-4 texels hold the span (plus a relative hair for rounding), so after snapping the origin
    // down by up to one texel and backing off one more, at least one texel of margin remains above.
    const double texelX = quantiseTexelSize(std::max(span.x * (1.0 + 1e-6) / double(width - 4), floorSize));
    const double texelY = quantiseTexelSize(std::max(span.y * (1.0 + 1e-6) / double(height - 4), floorSize));
    const double originX = (std::floor(lo.x / texelX) - 1.0) * texelX;
    const double originY = (std::floor(lo.y / texelY) - 1.0) * texelY;

    // Tight depth range with a small margin so the nearest and farthest leaves land inside [0, 1].
    const double depthMargin = std::max(span.z * 1e-4, 1e-6 * std::max({1.0, std::abs(lo.z), std::abs(hi.z)}));
    const double zNear = lo.z - depthMargin;
    const double zFar = hi.z + depthMargin;

    const double scaleX = 2.0 / (double(width) * texelX);
    const double scaleY = 2.0 / (double(height) * texelY);
    const double scaleZ = 1.0 / (zFar - zNear);
    double m[16] = {};
    for (int k = 0; k < 3; ++k) {
        m[4 * k + 0] = scaleX * axisX[k];
        m[4 * k + 1] = scaleY * axisY[k];
        m[4 * k + 2] = scaleZ * direction[k];
    }
    m[12] = -originX * scaleX - 1.0;
    m[13] = -originY * scaleY - 1.0;
    m[14] = -zNear * scaleZ;
    m[15] = 1.0;
    for (int i = 0; i < 16; ++i) {
        out[i] = float(m[i]);
        if (!std::isfinite(out[i])) return false;
    }
    return true;
}

Result createLightMap(LightPass* pass, uint32_t width, uint32_t height) {
    pass->mapState = {};
    pass->mapStale = true;
    Result r = createImage(pass->context, pass->colourFormat, {width, height}, 1, kLightMapUsage, VK_IMAGE_ASPECT_COLOR_BIT,
                           "light_pass.light_map", &pass->lightMap);
    // The view of the count image is its stencil aspect: what a usampler2D reads and the attachment writes.
    if (r == Result::Success && pass->stencilFormat != VK_FORMAT_UNDEFINED)
        r = createImage(pass->context, pass->stencilFormat, {width, height}, 1, kCountMapUsage, VK_IMAGE_ASPECT_STENCIL_BIT,
                        "light_pass.count_stencil", &pass->countMap);
    return r;
}

Result refit(LightPass* pass) {
    const glm::dvec3 direction(pass->lightDirection[0], pass->lightDirection[1], pass->lightDirection[2]);
    if (!fitLightProjection(pass, direction, pass->lightMap.extent.width, pass->lightMap.extent.height,
                            pass->worldToLight)) {
        pass->context->message(MessageSeverity::Error,
                               "setLight: the light projection fitted to the foliage bounds is not finite");
        pass->lightSet = false;
        return Result::InvalidArgument;
    }
    pass->lightSet = true;
    return Result::Success;
}

Result createPipeline(LightPass* pass) {
    const Context* context = pass->context;
    const VkDevice device = context->device();

    const VkDescriptorSetLayoutBinding binding{layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                               VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    Result r = createDescriptorSet(context, std::span(&binding, 1), "light pass", &pass->setLayout, &pass->descriptorPool,
                                   &pass->descriptorSet);
    if (r != Result::Success) return r;

    // The mask array always exists (1x1 opaque layer without masks), so the set is always complete.
    const VkDescriptorImageInfo maskInfo{pass->geometry.maskSampler, pass->geometry.masks.view,
                                         VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    write.dstSet = pass->descriptorSet;
    write.dstBinding = layout::kBindingAlphaMasks;
    write.descriptorCount = 1;
    write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    write.pImageInfo = &maskInfo;
    context->vk.vkUpdateDescriptorSets(device, 1, &write, 0, nullptr);

    r = createPipelineLayout(context, pass->setLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                             sizeof(layout::LightPassPush), "light pass pipeline layout", &pass->pipelineLayout);
    if (r != Result::Success) return r;

    VkShaderModule vertexModule = VK_NULL_HANDLE, fragmentModule = VK_NULL_HANDLE;
    r = createShaderModule(context, light_pass_vert, "light_pass.vert", &vertexModule);
    if (r == Result::Success) r = createShaderModule(context, light_pass_frag, "light_pass.frag", &fragmentModule);

    uint32_t specValues[4] = {pass->geometry.hasMasks ? VK_TRUE : VK_FALSE, pass->countWeighting ? VK_TRUE : VK_FALSE,
                              VK_FALSE, uint32_t(pass->encoding)};
    const VkSpecializationMapEntry specEntries[4] = {{layout::kSpecUseAlphaMask, 0, sizeof(VkBool32)},
                                                     {layout::kSpecCountWeighting, 4, sizeof(VkBool32)},
                                                     {layout::kSpecLightMapInitDraw, 8, sizeof(VkBool32)},
                                                     {layout::kSpecLightMapEncoding, 12, sizeof(uint32_t)}};
    const VkSpecializationInfo spec{4, specEntries, sizeof specValues, specValues};

    // The leaf id is not read by this pass. The opacity stays described even for opaque
    // foliage: the SPIR-V interface still declares the input (one shader, specialised), and
    // validation requires every declared input to be provided. kSpecCountWeighting = false leaves
    // the input unused after specialisation, so the driver drops the fetch itself (docs/features.md).
    const VkVertexInputAttributeDescription attributes[] = {
        packedVertexAttribute(layout::kAttrPosition), packedVertexAttribute(layout::kAttrTexcoord),
        packedVertexAttribute(layout::kAttrMaskLayer), packedVertexAttribute(layout::kAttrOpacity)};
    RasterPipelineDesc desc;
    desc.name = "light pass pipeline";
    desc.layout = pass->pipelineLayout;
    desc.vertexShader = vertexModule;
    desc.fragmentShader = fragmentModule;
    desc.specialization = &spec;
    desc.attributes = attributes;
    desc.colorFormat = pass->colourFormat;
    desc.stencilFormat = pass->stencilFormat;
    // Stencil-counting encodings: every leaf fragment increments its texel's stencil (clamped at 255), no test.
    desc.stencilIncrement = pass->stencilFormat != VK_FORMAT_UNDEFINED;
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
    // (canopy_bench_light --variants, docs/lighting.md). The stencil encodings have no A: the stencil counts.
    desc.blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT |
                                (pass->stencilFormat == VK_FORMAT_UNDEFINED ? VK_COLOR_COMPONENT_A_BIT : 0);
    if (r == Result::Success) r = createRasterPipeline(context, desc, &pass->pipeline);
    if (r == Result::Success && pass->initByDraw) {
        // The initialising draw: same shaders specialised, no blending, every channel written.
        specValues[2] = VK_TRUE;
        desc.name = "light map initialising pipeline";
        desc.stencilIncrement = false;  // the stencil is cleared by its load op
        desc.blend = {};
        desc.blend.colorWriteMask =
            VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
        r = createRasterPipeline(context, desc, &pass->initPipeline);
    }
    if (vertexModule) context->vk.vkDestroyShaderModule(device, vertexModule, context->allocator());
    if (fragmentModule) context->vk.vkDestroyShaderModule(device, fragmentModule, context->allocator());
    return r;
}

// The mean of 1 - transparency over the leaves (1 without transparencies): the weight a stencil-
// counted leaf stands for (Rg32fStencil).
float meanOpacity(const GeometryDesc& geometry) {
    if (!geometry.leafTransparency || geometry.leafCount == 0) return 1.f;
    double sum = 0.0;
    for (uint32_t i = 0; i < geometry.leafCount; ++i) sum += 1.0 - std::clamp(double(geometry.leafTransparency[i]), 0.0, 1.0);
    return float(sum / double(geometry.leafCount));
}

// True when some leaf drawn by the pass has transparency > 0 (its count weight differs from 1).
bool anyTranslucentLeaf(const GeometryDesc& geometry) {
    if (!geometry.leafTransparency) return false;
    for (uint32_t i = 0; i < geometry.leafCount; ++i)
        if (!(geometry.leafTransparency[i] <= 0.f)) return true;  // NaN counts as translucent: the upload clamps it
    return false;
}

Result checkDesc(const Context* context, const LightPassDesc& desc) {
    Result r = checkMapSize(context, "LightPassDesc", desc.width, desc.height);
    if (r != Result::Success) return r;
    if (desc.masks.alpha && !(desc.masks.cutoff >= 0.f && desc.masks.cutoff <= 1.f)) {
        context->message(MessageSeverity::Error, "LightPassDesc.masks.cutoff %g is outside [0, 1]", double(desc.masks.cutoff));
        return Result::InvalidArgument;
    }
    if (uint32_t(desc.encoding) > uint32_t(LightMapEncoding::Rg16UnormStencil)) {
        context->message(MessageSeverity::Error, "LightPassDesc.encoding %u is not a LightMapEncoding value",
                         uint32_t(desc.encoding));
        return Result::InvalidArgument;
    }
    if (uint32_t(desc.fit) > uint32_t(LightMapFit::Foliage)) {
        context->message(MessageSeverity::Error, "LightPassDesc.fit %u is not a LightMapFit value", uint32_t(desc.fit));
        return Result::InvalidArgument;
    }
    if (uint32_t(desc.init) > uint32_t(LightMapInit::Draw)) {
        context->message(MessageSeverity::Error, "LightPassDesc.init %u is not a LightMapInit value", uint32_t(desc.init));
        return Result::InvalidArgument;
    }
    return Result::Success;
}

}  // namespace

Result queryLightPassMemory(Context* context, const LightPassDesc& desc, MemoryReport* outReport) noexcept {
    if (!context || !outReport) return Result::InvalidArgument;
    *outReport = {};
    Result r = checkDesc(context, desc);
    if (r != Result::Success) return r;
    r = queryGeometryMemory(context, desc.geometry, desc.masks, /*foliageOnly*/ true, "light_pass", outReport);
    if (r != Result::Success) return r;
    VkFormat colour = VK_FORMAT_UNDEFINED, stencil = VK_FORMAT_UNDEFINED;
    r = chooseFormats(context, desc.encoding, &colour, &stencil);
    if (r != Result::Success) return r;
    addMemoryEntry(outReport, "light_pass.light_map",
                   imageMemorySize(context, colour, {desc.width, desc.height}, 1, kLightMapUsage), false);
    if (stencil != VK_FORMAT_UNDEFINED)
        addMemoryEntry(outReport, "light_pass.count_stencil",
                       imageMemorySize(context, stencil, {desc.width, desc.height}, 1, kCountMapUsage), false);
    return Result::Success;
}

Result createLightPass(Context* context, const LightPassDesc& desc, LightPass** outPass) noexcept {
    if (!outPass) return Result::InvalidArgument;
    *outPass = nullptr;
    if (!context) return Result::InvalidArgument;
    Result r = checkDesc(context, desc);
    if (r != Result::Success) return r;

    LightPass* pass = hostNew<LightPass>(context);
    if (!pass) {
        context->message(MessageSeverity::Error, "createLightPass: out of host memory");
        return Result::OutOfHostMemory;
    }
    pass->context = context;
    pass->maskCutoff = desc.masks.cutoff;
    pass->countWeighting = desc.forceCountWeighting || anyTranslucentLeaf(desc.geometry);
    pass->reuseUnchangedMap = desc.reuseUnchangedMap;
    pass->fit = desc.fit;
    pass->encoding = desc.encoding;
    if (countsWithStencil(pass->encoding)) {
        // The stencil counts fragments: every leaf weighs 1 there, W = N x the foliage's mean opacity.
        pass->countScale = meanOpacity(desc.geometry);
        pass->countWeighting = false;
    } else {
        pass->countScale = pass->encoding == LightMapEncoding::Rgba16Unorm ? layout::kLightMapUnormCountRange : 1.f;
    }
    // Auto: lavapipe clears 1-, 2- and 4-byte texels with a fill and wider ones one memcpy per texel
    // (docs/lighting.md, "Initialising the map"): only the wide targets are initialised by a draw.
    const bool wideTexel = colourFormatOf(desc.encoding) != VK_FORMAT_R16G16_UNORM;
    pass->initByDraw = desc.init == LightMapInit::Draw ||
                       (desc.init == LightMapInit::Auto && wideTexel &&
                        context->properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
    r = chooseFormats(context, desc.encoding, &pass->colourFormat, &pass->stencilFormat);
    if (r == Result::Success)
        r = createGeometryBuffers(context, desc.geometry, desc.masks, /*foliageOnly*/ true, "light_pass", &pass->geometry);
    if (r == Result::Success && pass->fit == LightMapFit::Foliage)
        buildOutline(desc.geometry, pass->geometry.boundsMin, pass->geometry.boundsMax, &pass->outline);
    if (r == Result::Success) r = createLightMap(pass, desc.width, desc.height);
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
    if (r == Result::Success) r = createPipeline(pass);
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
    if (r != Result::Success) {
        destroyLightPass(pass);
        return r;
    }
    *outPass = pass;
    return Result::Success;
}

Result setLight(LightPass* pass, const DirectionalLight& light) noexcept {
    if (!pass) return Result::InvalidArgument;
    const glm::dvec3 d(light.direction[0], light.direction[1], light.direction[2]);
    const double length = glm::length(d);
    if (!std::isfinite(length) || length < 1e-12) {
        pass->context->message(MessageSeverity::Error,
                               "setLight: DirectionalLight.direction (%g, %g, %g) must be finite and non-zero",
                               double(light.direction[0]), double(light.direction[1]), double(light.direction[2]));
        return Result::InvalidArgument;
    }
    const glm::dvec3 unit = d / length;
    float next[3];
    for (int k = 0; k < 3; ++k) next[k] = float(unit[k]);
    // The same direction again changes nothing: the map recorded for it stays valid.
    if (pass->lightSet && next[0] == pass->lightDirection[0] && next[1] == pass->lightDirection[1] &&
        next[2] == pass->lightDirection[2])
        return Result::Success;
    std::memcpy(pass->lightDirection, next, sizeof next);
    pass->mapStale = true;
    return refit(pass);
}

// The host must make sure no pending command buffer still uses the old light map (wait for its
// fence): the image, its view and its contents are replaced; the map starts UNDEFINED again and
// the projection is refitted to the new size.
Result resizeLightMap(LightPass* pass, uint32_t width, uint32_t height) noexcept {
    if (!pass) return Result::InvalidArgument;
    Result r = checkMapSize(pass->context, "resizeLightMap", width, height);
    if (r != Result::Success) return r;
    destroyImage(pass->context, &pass->lightMap);
    destroyImage(pass->context, &pass->countMap);
    r = createLightMap(pass, width, height);
    if (r != Result::Success) return r;
    return pass->lightSet ? refit(pass) : Result::Success;
}

namespace {

// The states of the two images inside the raster pass.
constexpr ImageState kColourAttachment{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                       VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
constexpr ImageState kStencilAttachment{
    VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};

// Moves the light map from `colourFrom` to `colourTo` and, for Rg32fStencil, the count image from
// `stencilFrom` to `stencilTo` (the access of a `from` state is what must be made available).
void mapBarriers(const LightPass* pass, VkCommandBuffer cmd, const ImageState& colourFrom, const ImageState& stencilFrom,
                 const ImageState& colourTo, const ImageState& stencilTo) {
    imageBarrier(pass->context, cmd, pass->lightMap.image, VK_IMAGE_ASPECT_COLOR_BIT, colourFrom.layout, colourTo.layout,
                 colourFrom.stage, colourFrom.access, colourTo.stage, colourTo.access);
    if (pass->countMap.image)
        imageBarrier(pass->context, cmd, pass->countMap.image, countBarrierAspect(pass->stencilFormat), stencilFrom.layout,
                     stencilTo.layout, stencilFrom.stage, stencilFrom.access, stencilTo.stage, stencilTo.access);
}

}  // namespace

Result recordLightPass(LightPass* pass, VkCommandBuffer cmd, const ImageState& consumer) noexcept {
    if (!pass || !cmd) return Result::InvalidArgument;
    const Context* context = pass->context;
    if (!pass->lightSet) {
        context->message(MessageSeverity::Error, "recordLightPass: call setLight before recording the light pass");
        return Result::InvalidArgument;
    }
    if (!pass->lightMap.image) {
        context->message(MessageSeverity::Error, "recordLightPass: the light map is missing (a failed resizeLightMap?)");
        return Result::InvalidArgument;
    }
    if (consumer.layout == VK_IMAGE_LAYOUT_UNDEFINED || consumer.layout == VK_IMAGE_LAYOUT_PREINITIALIZED) {
        context->message(MessageSeverity::Error, "recordLightPass: consumer.layout %d cannot be a destination layout",
                         int(consumer.layout));
        return Result::InvalidArgument;
    }
    const auto& vk = context->vk;
    const VkExtent2D extent = pass->lightMap.extent;

    const bool stencilCount = pass->countMap.image != VK_NULL_HANDLE;
    if (pass->reuseUnchangedMap && !pass->mapStale && pass->mapState.layout != VK_IMAGE_LAYOUT_UNDEFINED) {
        // Reuse: nothing changed since the last raster. Only move the map to the new consumer state.
        const ImageState& from = pass->mapState;
        if (from.layout != consumer.layout || from.stage != consumer.stage || from.access != consumer.access)
            mapBarriers(pass, cmd, {from.layout, from.stage, VK_ACCESS_2_NONE}, {from.layout, from.stage, VK_ACCESS_2_NONE},
                        consumer, consumer);
        pass->mapState = consumer;
        pass->lightMap.layout = consumer.layout;
        return Result::Success;
    }

    recordGeometryUpload(context, cmd, &pass->geometry);
    vk.vkCmdResetQueryPool(cmd, pass->queryPool, 0, 2);

    // From wherever the consumer left it; the contents are cleared, only the earlier reads must finish.
    const ImageState from{pass->mapState.layout, pass->mapState.stage, VK_ACCESS_2_NONE};
    mapBarriers(pass, cmd, from, from, kColourAttachment, kStencilAttachment);
    vk.vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pass->queryPool, 0);

    VkRenderingAttachmentInfo attachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    attachment.imageView = pass->lightMap.view;
    attachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    // Every texel starts empty: Zn = 1 > Zf = 1 - 1 = 0, count 0 (canopy_layouts.h). Either the load
    // op clears, or the first draw below writes it over the whole map (LightMapInit).
    attachment.loadOp = pass->initByDraw ? VK_ATTACHMENT_LOAD_OP_DONT_CARE : VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    attachment.clearValue.color = {{1.f, 1.f, 1.f, 0.f}};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, extent};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &attachment;
    // Stencil encodings: the stencil starts at 0 by its load op (1-byte texels: cheap to clear everywhere).
    VkRenderingAttachmentInfo stencil{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    stencil.imageView = pass->countMap.view;
    stencil.imageLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    stencil.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    stencil.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    stencil.clearValue.depthStencil = {1.f, 0u};
    if (stencilCount) rendering.pStencilAttachment = &stencil;
    vk.vkCmdBeginRendering(cmd, &rendering);

    const VkViewport viewport{0.f, 0.f, float(extent.width), float(extent.height), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, extent};
    vk.vkCmdSetViewport(cmd, 0, 1, &viewport);
    vk.vkCmdSetScissor(cmd, 0, 1, &scissor);
    vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->pipelineLayout, 0, 1, &pass->descriptorSet, 0,
                               nullptr);
    layout::LightPassPush push{};
    std::memcpy(&push.worldToLight, pass->worldToLight, sizeof pass->worldToLight);
    push.maskCutoff = glm::vec4(pass->maskCutoff, 0.f, 0.f, 0.f);
    vk.vkCmdPushConstants(cmd, pass->pipelineLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                          sizeof push, &push);
    const VkDeviceSize offset = 0;
    vk.vkCmdBindVertexBuffers(cmd, 0, 1, &pass->geometry.vertices.buffer, &offset);
    vk.vkCmdBindIndexBuffer(cmd, pass->geometry.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    if (pass->initByDraw) {
        // Blending happens in primitive order within the pass: the leaves see the initialised texels.
        vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->initPipeline);
        vk.vkCmdDraw(cmd, 3, 1, 0, 0);
    }
    vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->pipeline);
    vk.vkCmdDrawIndexed(cmd, pass->geometry.indexCount, 1, 0, 0, 0);
    vk.vkCmdEndRendering(cmd);

    vk.vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pass->queryPool, 1);
    const ImageState colourWritten{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, kColourAttachment.stage,
                                   VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
    const ImageState stencilWritten{VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL, kStencilAttachment.stage,
                                    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};
    mapBarriers(pass, cmd, colourWritten, stencilWritten, consumer, consumer);
    pass->mapState = consumer;
    pass->lightMap.layout = consumer.layout;
    pass->timingRecorded = true;
    pass->mapStale = false;
    ++pass->rasterCount;
    return Result::Success;
}

LightMapInfo lightMapInfo(const LightPass* pass) noexcept {
    LightMapInfo info{};
    if (!pass) return info;
    info.image = pass->lightMap.image;
    info.view = pass->lightMap.view;
    info.sampler = pass->lightMapSampler;
    info.layout = pass->mapState.layout;
    info.extent = pass->lightMap.extent;
    std::memcpy(info.worldToLight, pass->worldToLight, sizeof info.worldToLight);
    std::memcpy(info.lightDirection, pass->lightDirection, sizeof info.lightDirection);
    info.encoding = pass->encoding;
    info.format = pass->colourFormat;
    info.countFormat = pass->stencilFormat;
    info.countScale = pass->countScale;
    info.countImage = pass->countMap.image;
    info.countView = pass->countMap.view;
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

void invalidateLightMap(LightPass* pass) noexcept {
    if (pass) pass->mapStale = true;
}

uint64_t lightPassRasterCount(const LightPass* pass) noexcept { return pass ? pass->rasterCount : 0; }

LightPassFeatures lightPassFeatures(const LightPass* pass) noexcept {
    if (!pass) return {false, false, false};
    return {pass->countWeighting, pass->geometry.hasMasks, pass->initByDraw};
}

void destroyLightPass(LightPass* pass) noexcept {
    if (!pass) return;
    const Context* context = pass->context;
    const VkDevice device = context->device();
    const auto& vk = context->vk;
    if (pass->queryPool) vk.vkDestroyQueryPool(device, pass->queryPool, context->allocator());
    if (pass->pipeline) vk.vkDestroyPipeline(device, pass->pipeline, context->allocator());
    if (pass->initPipeline) vk.vkDestroyPipeline(device, pass->initPipeline, context->allocator());
    if (pass->pipelineLayout) vk.vkDestroyPipelineLayout(device, pass->pipelineLayout, context->allocator());
    if (pass->descriptorPool) vk.vkDestroyDescriptorPool(device, pass->descriptorPool, context->allocator());
    if (pass->setLayout) vk.vkDestroyDescriptorSetLayout(device, pass->setLayout, context->allocator());
    if (pass->lightMapSampler) vk.vkDestroySampler(device, pass->lightMapSampler, context->allocator());
    destroyImage(context, &pass->lightMap);
    destroyImage(context, &pass->countMap);
    destroyGeometryBuffers(context, &pass->geometry);
    hostDelete(context, pass);
}

}  // namespace canopy
