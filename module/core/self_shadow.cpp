// Per-asset self-shadow maps (InstancedLightPassDesc::selfShadowBuckets; docs/forest.md "Self-shadow
// maps"). A tree's own shadow depends only on the light direction in its object frame; for trees that
// turn about their up axis that direction has one y for all and an azimuth per instance. So each asset
// slot gets K maps of its mesh alone, in object space, along the directions of azimuth 2 pi k / K:
// their texels are the asset's whatever the tree's distance from the camera (the cascades' grow with
// it), and they stay valid as long as the light's y does (a fixed sun draws them once).
//
// Every layer is fitted to the same vertical cylinder around the mesh's rest bounds (its projection
// does not depend on the azimuth), so shading computes each bucket's matrix from four numbers instead
// of reading K matrices (canopySelfShadowMatrix in glsl/canopy_self_shadow.glsl is this file's
// selfShadowMatrix in float). The layers are drawn with the pass's own pipelines and encoding.
#include <canopy/canopy_layouts.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "light_pass_internal.h"

namespace canopy {

namespace {

// A map's margin: the cylinder is widened by two texels on each side, so no leaf lands in the edge
// texels the lookup clamps to.
double paddingOf(uint32_t size) { return 1.0 + 4.0 / double(size); }

uint32_t layerCount(const SelfShadowMaps& maps) { return maps.buckets * maps.slots; }

// The slot's cylinder: around the mesh's rest bounds, axis along object y.
void fitSlot(SelfShadowSlot* slot, const FoliageMesh* mesh, LightMapEncoding encoding) {
    float lo[3], hi[3];
    meshBounds(mesh, nullptr, lo, hi);
    for (int k = 0; k < 3; ++k) slot->centre[k] = 0.5f * (lo[k] + hi[k]);
    const double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
    // A flat mesh (all leaves in one plane) still needs a finite window and depth range.
    const double floor = 1e-6 * (1.0 + std::max({std::abs(dx), std::abs(dy), std::abs(dz)}));
    slot->radius = float(std::max(0.5 * std::sqrt(dx * dx + dz * dz), floor));
    slot->halfHeight = float(std::max(0.5 * dy, floor));
    slot->countScale = countsWithStencil(encoding)                   ? mesh->meanOpacity
                       : encoding == LightMapEncoding::Rgba16Unorm ? layout::kLightMapUnormCountRange
                                                                   : 1.f;
}

// A host passes the y in float, Canopy derives it in double: below this the layers drawn stand (a
// shift of 1e-6 in y moves a ray through a 10 m crown by 10 um).
bool lightYChanged(double drawn, double now) { return std::abs(drawn - now) > 1e-6; }

// The light's y the frame asks for: given, or the direction's own.
double frameLightY(const LightPassFrame& frame, const glm::dvec3& direction) {
    return frame.selfShadowLightY == kSelfShadowFromLight ? direction.y : double(frame.selfShadowLightY);
}

}  // namespace

void selfShadowMatrix(const float centre[3], double radius, double halfHeight, double lightY, uint32_t k, uint32_t buckets,
                      uint32_t size, double out[16]) noexcept {
    const double phi = 2.0 * M_PI * double(k) / double(buckets);
    const double y = std::clamp(lightY, -1.0, 1.0), horizontal = std::sqrt(std::max(0.0, 1.0 - y * y));
    const glm::dvec3 along(horizontal * std::cos(phi), y, horizontal * std::sin(phi));  // the way the light travels
    const glm::dvec3 across(-std::sin(phi), 0.0, std::cos(phi));
    const glm::dvec3 up = glm::cross(along, across);
    // The cylinder's half extent along a unit vector u: radius |u_xz| + halfHeight |u_y|.
    const double pad = paddingOf(size);
    const double ex = radius * pad, ey = (halfHeight * horizontal + radius * std::abs(y)) * pad;
    const double ez = (halfHeight * std::abs(y) + radius * horizontal) * pad;
    const glm::dvec3 c(centre[0], centre[1], centre[2]);
    const glm::dvec3 rows[3] = {across / ex, up / ey, along / (2.0 * ez)};
    std::fill(out, out + 16, 0.0);
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) out[4 * col + row] = rows[row][col];
        out[12 + row] = -glm::dot(rows[row], c) + (row == 2 ? 0.5 : 0.0);
    }
    out[15] = 1.0;
}

Result checkSelfShadowDesc(const Context* context, const InstancedLightPassDesc& desc) noexcept {
    if (desc.selfShadowBuckets == 0) return Result::Success;
    if (desc.selfShadowBuckets > kMaxSelfShadowBuckets) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.selfShadowBuckets %u is outside 0..%u", desc.selfShadowBuckets,
                         kMaxSelfShadowBuckets);
        return Result::InvalidArgument;
    }
    if (desc.lightType != LightType::Directional) {
        context->message(MessageSeverity::Error,
                         "InstancedLightPassDesc.selfShadowBuckets %u: self-shadow maps are for directional lights only (a spot's "
                         "or point's direction in a tree's frame changes across the tree)",
                         desc.selfShadowBuckets);
        return Result::InvalidArgument;
    }
    if (desc.selfShadowAssets < 1 || desc.selfShadowAssets > kMaxSelfShadowAssets) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.selfShadowAssets %u is outside 1..%u", desc.selfShadowAssets,
                         kMaxSelfShadowAssets);
        return Result::InvalidArgument;
    }
    const uint32_t maxSize = std::min(kMaxLightMapSize, context->properties.limits.maxImageDimension2D);
    if (desc.selfShadowMapSize < kMinLightMapSize || desc.selfShadowMapSize > maxSize) {
        context->message(MessageSeverity::Error, "InstancedLightPassDesc.selfShadowMapSize %u is outside %u..%u", desc.selfShadowMapSize,
                         kMinLightMapSize, maxSize);
        return Result::InvalidArgument;
    }
    const uint32_t layers = desc.selfShadowBuckets * desc.selfShadowAssets;
    if (layers > context->properties.limits.maxImageArrayLayers) {
        context->message(MessageSeverity::Error,
                         "InstancedLightPassDesc: %u self-shadow layers (selfShadowAssets x selfShadowBuckets) exceed the device's "
                         "maxImageArrayLayers %u",
                         layers, context->properties.limits.maxImageArrayLayers);
        return Result::Unsupported;
    }
    return Result::Success;
}

void addSelfShadowEntries(const Context* context, const InstancedLightPassDesc& desc, VkFormat colour, VkFormat stencil,
                          MemoryReport* report) noexcept {
    if (desc.selfShadowBuckets == 0) return;
    const uint32_t layers = desc.selfShadowBuckets * desc.selfShadowAssets;
    const VkExtent2D extent{desc.selfShadowMapSize, desc.selfShadowMapSize};
    addMemoryEntry(report, "light_pass.self_shadow_maps", imageMemorySize(context, colour, extent, layers, kLightMapUsage), false);
    if (stencil != VK_FORMAT_UNDEFINED)
        addMemoryEntry(report, "light_pass.self_shadow_counts", imageMemorySize(context, stencil, extent, layers, kCountMapUsage),
                       false);
}

Result createSelfShadowMaps(LightPass* pass, const InstancedLightPassDesc& desc) noexcept {
    SelfShadowMaps& maps = pass->self;
    if (desc.selfShadowBuckets == 0) return Result::Success;
    const Context* context = pass->context;
    const uint32_t layers = desc.selfShadowBuckets * desc.selfShadowAssets;
    maps.layerViews = static_cast<VkImageView*>(hostAllocate(context, 2 * sizeof(VkImageView) * layers, alignof(VkImageView)));
    if (!maps.layerViews) {
        context->message(MessageSeverity::Error, "createInstancedLightPass: out of host memory for %u self-shadow layer views", layers);
        return Result::OutOfHostMemory;
    }
    std::fill(maps.layerViews, maps.layerViews + 2 * layers, VK_NULL_HANDLE);
    maps.buckets = desc.selfShadowBuckets;
    maps.slots = desc.selfShadowAssets;
    maps.size = desc.selfShadowMapSize;
    const VkExtent2D extent{maps.size, maps.size};
    Result r = createLayeredImage(context, pass->colourFormat, extent, layers, kLightMapUsage, VK_IMAGE_ASPECT_COLOR_BIT,
                                  "light_pass.self_shadow_maps", &maps.map, &maps.arrayView, maps.layerViews);
    if (r == Result::Success && pass->stencilFormat != VK_FORMAT_UNDEFINED)
        r = createLayeredImage(context, pass->stencilFormat, extent, layers, kCountMapUsage, VK_IMAGE_ASPECT_STENCIL_BIT,
                               "light_pass.self_shadow_counts", &maps.countMap, &maps.countArrayView, maps.layerViews + layers);
    return r;
}

void destroySelfShadowMaps(LightPass* pass) noexcept {
    SelfShadowMaps& maps = pass->self;
    const Context* context = pass->context;
    const uint32_t layers = layerCount(maps);
    const Image* images[2] = {&maps.map, &maps.countMap};
    VkImageView* arrays[2] = {&maps.arrayView, &maps.countArrayView};
    for (int i = 0; i < 2; ++i) {
        for (uint32_t layer = 0; maps.layerViews && layer < layers; ++layer) {
            VkImageView view = maps.layerViews[i * layers + layer];
            if (view && view != images[i]->view) context->vk.vkDestroyImageView(context->device(), view, context->allocator());
        }
        if (*arrays[i] && *arrays[i] != images[i]->view)
            context->vk.vkDestroyImageView(context->device(), *arrays[i], context->allocator());
        *arrays[i] = VK_NULL_HANDLE;
    }
    destroyImage(context, &maps.map);
    destroyImage(context, &maps.countMap);
    hostFree(context, maps.layerViews);
    maps = {};
}

Result checkSelfShadowFrame(const LightPass* pass, const LightPassFrame& frame, const glm::dvec3& direction, const char* caller) noexcept {
    const Context* context = pass->context;
    const SelfShadowMaps& maps = pass->self;
    const double y = frameLightY(frame, direction);
    if (maps.buckets > 0 && !(std::isfinite(y) && y >= -1.0 && y <= 1.0)) {
        context->message(MessageSeverity::Error,
                         "%s: LightPassFrame.selfShadowLightY %g must be in [-1, 1] (or kSelfShadowFromLight)", caller,
                         double(frame.selfShadowLightY));
        return Result::InvalidArgument;
    }
    const FoliageMesh* slotMesh[kMaxSelfShadowAssets] = {};
    // A pass without maps ignores the slots: one draw list may serve the sun's pass and a spot's.
    for (uint32_t d = 0; maps.buckets > 0 && d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        if (draw.selfShadowSlot == kNoSelfShadow) continue;
        if (draw.selfShadowSlot >= maps.slots) {
            context->message(MessageSeverity::Error,
                             "%s: draws[%u].selfShadowSlot %u is not below the pass's selfShadowAssets %u (InstancedLightPassDesc; "
                             "kNoSelfShadow for none)",
                             caller, d, draw.selfShadowSlot, maps.slots);
            return Result::InvalidArgument;
        }
        const FoliageMesh*& mesh = slotMesh[draw.selfShadowSlot];
        if (mesh && mesh != draw.mesh) {
            context->message(MessageSeverity::Error, "%s: draws[%u].selfShadowSlot %u is named by draws of two different meshes",
                             caller, d, draw.selfShadowSlot);
            return Result::InvalidArgument;
        }
        mesh = draw.mesh;
    }
    return Result::Success;
}

void setSelfShadowLight(LightPass* pass, const LightPassFrame& frame, const glm::dvec3& direction) noexcept {
    pass->self.lightY = frameLightY(frame, direction);
}

namespace {

// The K layers of one slot: its mesh, whole and at rest, through the identity.
void drawSlot(LightPass* pass, VkCommandBuffer cmd, uint32_t s, const FoliageMesh* mesh) {
    SelfShadowMaps& maps = pass->self;
    SelfShadowSlot& slot = maps.slot[s];
    fitSlot(&slot, mesh, pass->encoding);
    VkPipeline pipeline = VK_NULL_HANDLE;
    lightPassPipeline(pass, drawFormat(mesh, nullptr), &pipeline);  // made by prepareSelfShadowPipelines
    const auto& vk = pass->context->vk;
    const uint32_t layers = layerCount(maps);
    for (uint32_t k = 0; k < maps.buckets; ++k) {
        const uint32_t layer = s * maps.buckets + k;
        vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->pipelineLayout, 0, 1, &mesh->descriptorSet, 0, nullptr);
        beginRenderingInto(pass, cmd, maps.layerViews[layer], maps.countMap.image ? maps.layerViews[layers + layer] : VK_NULL_HANDLE,
                           {maps.size, maps.size}, true);
        double precise[16];
        selfShadowMatrix(slot.centre, slot.radius, slot.halfHeight, maps.lightY, k, maps.buckets, maps.size, precise);
        float matrix[16];
        for (int i = 0; i < 16; ++i) matrix[i] = float(precise[i]);
        vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
        pushHostRowsMatrix(pass, cmd, matrix, mesh->maskCutoff);
        bindMeshStreams(pass->context, cmd, mesh, pass->defaults.buffer, pass->defaults.buffer, 0, layout::kInstanceStride);
        vk.vkCmdDrawIndexed(cmd, mesh->indexCount, 1, 0, 0, 0);
        endMapRendering(pass, cmd);
    }
    slot.mesh = mesh;
    slot.lightY = maps.lightY;
    slot.drawn = true;
    maps.layersDrawn += maps.buckets;
}

void moveSelfShadowImages(const LightPass* pass, VkCommandBuffer cmd, const ImageState& colourFrom, const ImageState& stencilFrom,
                          const ImageState& colourTo, const ImageState& stencilTo) {
    const SelfShadowMaps& maps = pass->self;
    imageBarrier(pass->context, cmd, maps.map.image, VK_IMAGE_ASPECT_COLOR_BIT, colourFrom.layout, colourTo.layout, colourFrom.stage,
                 colourFrom.access, colourTo.stage, colourTo.access);
    if (maps.countMap.image)
        imageBarrier(pass->context, cmd, maps.countMap.image, countBarrierAspect(pass->stencilFormat), stencilFrom.layout,
                     stencilTo.layout, stencilFrom.stage, stencilFrom.access, stencilTo.stage, stencilTo.access);
}

}  // namespace

Result prepareSelfShadowPipelines(LightPass* pass, const LightPassFrame& frame) noexcept {
    for (uint32_t d = 0; pass->self.buckets > 0 && d < frame.drawCount; ++d) {
        if (frame.draws[d].selfShadowSlot == kNoSelfShadow) continue;
        VkPipeline pipeline = VK_NULL_HANDLE;
        const Result r = lightPassPipeline(pass, drawFormat(frame.draws[d].mesh, nullptr), &pipeline);
        if (r != Result::Success) return r;
    }
    return Result::Success;
}

void recordSelfShadowMaps(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame, const ImageState& consumer,
                          bool redraw) noexcept {
    SelfShadowMaps& maps = pass->self;
    if (maps.buckets == 0) return;
    const FoliageMesh* stale[kMaxSelfShadowAssets] = {};
    bool any = false;
    for (uint32_t d = 0; redraw && d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        if (draw.selfShadowSlot == kNoSelfShadow || draw.instanceCount == 0) continue;
        const SelfShadowSlot& slot = maps.slot[draw.selfShadowSlot];
        if (slot.drawn && slot.mesh == draw.mesh && !lightYChanged(slot.lightY, maps.lightY)) continue;
        stale[draw.selfShadowSlot] = draw.mesh;
        any = true;
    }
    if (any) {
        // The layers not drawn again keep their contents: the move starts from where they are (the
        // first one from UNDEFINED, before any layer holds anything).
        const ImageState from{maps.state.layout, maps.state.stage, VK_ACCESS_2_NONE};
        moveSelfShadowImages(pass, cmd, from, from, kColourAttachment, kStencilAttachment);
        for (uint32_t s = 0; s < maps.slots; ++s)
            if (stale[s]) drawSlot(pass, cmd, s, stale[s]);
        const ImageState colourWritten{kColourAttachment.layout, kColourAttachment.stage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
        const ImageState stencilWritten{kStencilAttachment.layout, kStencilAttachment.stage,
                                        VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};
        moveSelfShadowImages(pass, cmd, colourWritten, stencilWritten, consumer, consumer);
    } else if (maps.state.layout != consumer.layout || maps.state.stage != consumer.stage || maps.state.access != consumer.access) {
        const ImageState from{maps.state.layout, maps.state.stage, VK_ACCESS_2_NONE};
        moveSelfShadowImages(pass, cmd, from, from, consumer, consumer);
    }
    maps.state = consumer;
}

void selfShadowInfo(const LightPass* pass, LightCascadesInfo* info) noexcept {
    const SelfShadowMaps& maps = pass->self;
    info->selfShadowImage = maps.map.image;
    info->selfShadowCountImage = maps.countMap.image;
    info->selfShadowArrayView = maps.arrayView;
    info->selfShadowCountArrayView = maps.countArrayView;
    info->selfShadowLayersDrawn = maps.layersDrawn;
    info->selfShadow = {};
    if (maps.buckets == 0) return;
    info->selfShadow.params[0] = float(maps.buckets);
    info->selfShadow.params[1] = float(maps.lightY);
    info->selfShadow.params[2] = float(maps.slots);
    for (uint32_t s = 0; s < maps.slots; ++s) {
        const SelfShadowSlot& slot = maps.slot[s];
        float* a = info->selfShadow.asset[2 * s];
        float* b = info->selfShadow.asset[2 * s + 1];
        std::memcpy(a, slot.centre, sizeof slot.centre);
        a[3] = slot.radius;
        b[0] = slot.halfHeight;
        b[1] = slot.countScale;
        b[2] = float(uint32_t(pass->encoding));
        b[3] = slot.drawn && !lightYChanged(slot.lightY, maps.lightY) ? 1.f : 0.f;
    }
}

static_assert(sizeof(SelfShadowShadingBlock) == sizeof(layout::SelfShadowShading));
static_assert(kMaxSelfShadowAssets == layout::kMaxSelfShadowAssets);

}  // namespace canopy
