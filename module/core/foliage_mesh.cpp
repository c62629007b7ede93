// Foliage meshes: one per tree asset, in object space, drawn by any number of instances.
//
// CpuArrays: the GeometryDesc is validated and packed into canopy_layouts.h's PackedVertex once
// (geometry_upload.cpp), the first record that draws the mesh copies it to device memory. The four
// vertex streams of the light pass all read that one buffer at the packed offsets.
// HostBuffers: the host's buffers are validated by their description only (Canopy cannot read
// them) and bound in place at every draw; each stream has its own buffer, offset, stride and
// format. An absent attribute reads the pass's constant stream (stride 0): texcoord (0, 0), no mask,
// opacity 1, no wind. The formats are pipeline state, so each format tuple gets its own pipeline
// (light_pass.cpp keeps a small cache keyed by MeshVertexFormat).
// Level of detail (docs/lod.md): a mesh made with leafGrowth has a fifth stream, each vertex's leaf
// centre, about which a draw's FoliageDraw::leafGrowth scales the leaf (CpuArrays: computed here as
// the mean of the vertices carrying the leaf id; HostBuffers: the host's stream).
// Wind: CpuArrays with GeometryDesc::wind keep the WindVertex records after the packed vertices (two
// more streams of the same buffer); host meshes may give windPivot/windWeights streams. The wind
// specialisation is chosen per draw: on only when the mesh has wind streams AND the frame has wind.
#include <canopy/canopy_layouts.h>
#include <canopy/wind.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <new>
#include <vector>

#include "light_pass_internal.h"

namespace canopy {

namespace {

struct FormatInfo {
    VkFormat format;
    uint32_t bytes;          // size of one element
    uint32_t componentBytes; // alignment the offset and stride must keep
};

constexpr FormatInfo kPositionFormats[] = {{VK_FORMAT_R32G32B32_SFLOAT, 12, 4},
                                           {VK_FORMAT_R32G32B32A32_SFLOAT, 16, 4},
                                           {VK_FORMAT_R16G16B16A16_SFLOAT, 8, 2}};
constexpr FormatInfo kTexcoordFormats[] = {
    {VK_FORMAT_R32G32_SFLOAT, 8, 4}, {VK_FORMAT_R16G16_SFLOAT, 4, 2}, {VK_FORMAT_R16G16_UNORM, 4, 2}};
constexpr FormatInfo kMaskLayerFormats[] = {{VK_FORMAT_R32_UINT, 4, 4}, {VK_FORMAT_R16_UINT, 2, 2}, {VK_FORMAT_R8_UINT, 1, 1}};
constexpr FormatInfo kOpacityFormats[] = {{VK_FORMAT_R32_SFLOAT, 4, 4}, {VK_FORMAT_R16_SFLOAT, 2, 2}, {VK_FORMAT_R8_UNORM, 1, 1}};
constexpr FormatInfo kLeafIdFormats[] = {{VK_FORMAT_R32_UINT, 4, 4}, {VK_FORMAT_R16_UINT, 2, 2}};
constexpr FormatInfo kWindFormats[] = {{VK_FORMAT_R32G32B32A32_SFLOAT, 16, 4}, {VK_FORMAT_R16G16B16A16_SFLOAT, 8, 2}};

template <size_t N>
const FormatInfo* findFormat(const FormatInfo (&list)[N], VkFormat format) {
    for (const FormatInfo& f : list)
        if (f.format == format) return &f;
    return nullptr;
}

template <size_t N>
Result checkAttribute(const Context* context, const char* owner, const char* name, const HostVertexAttribute& a,
                      const FormatInfo (&formats)[N], bool required) {
    if (!a.buffer) {
        if (!required) return Result::Success;
        context->message(MessageSeverity::Error, "%s: buffers.%s.buffer is VK_NULL_HANDLE (the attribute is required)", owner, name);
        return Result::InvalidArgument;
    }
    const FormatInfo* f = findFormat(formats, a.format);
    if (!f) {
        context->message(MessageSeverity::Error, "%s: buffers.%s.format %d is not one of the accepted formats (canopy.h)", owner, name,
                         int(a.format));
        return Result::InvalidArgument;
    }
    const uint32_t maxStride = context->properties.limits.maxVertexInputBindingStride;
    if (a.stride < f->bytes || a.stride > maxStride || a.stride % f->componentBytes != 0 || a.offset % f->componentBytes != 0) {
        context->message(MessageSeverity::Error,
                         "%s: buffers.%s stride %u / offset %llu: the stride must be %u..%u and both multiples of %u", owner,
                         name, a.stride, static_cast<unsigned long long>(a.offset), f->bytes, maxStride, f->componentBytes);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

bool finiteBox(const float lo[3], const float hi[3]) {
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]) || !(lo[k] <= hi[k])) return false;
    return true;
}

}  // namespace

Result checkHostGeometry(const Context* context, const HostGeometryDesc& g, const char* owner, bool bake) noexcept {
    Result r = checkAttribute(context, owner, "position", g.position, kPositionFormats, true);
    if (r == Result::Success) r = checkAttribute(context, owner, "texcoord", g.texcoord, kTexcoordFormats, false);
    if (r == Result::Success) r = checkAttribute(context, owner, "maskLayer", g.maskLayer, kMaskLayerFormats, false);
    if (r == Result::Success && !bake) r = checkAttribute(context, owner, "opacity", g.opacity, kOpacityFormats, false);
    if (r == Result::Success && !bake) r = checkAttribute(context, owner, "leafCentre", g.leafCentre, kPositionFormats, false);
    if (r == Result::Success && bake) r = checkAttribute(context, owner, "leafId", g.leafId, kLeafIdFormats, true);
    if (r == Result::Success && !bake) r = checkAttribute(context, owner, "windPivot", g.windPivot, kWindFormats, false);
    if (r == Result::Success && !bake) r = checkAttribute(context, owner, "windWeights", g.windWeights, kWindFormats, false);
    if (r != Result::Success) return r;
    if (!bake && g.leafCentre.buffer && !(std::isfinite(g.leafRadius) && g.leafRadius > 0.f)) {
        context->message(MessageSeverity::Error,
                         "%s: buffers.leafRadius must be finite and > 0 with buffers.leafCentre (it bounds grown leaves)", owner);
        return Result::InvalidArgument;
    }
    if (!bake && (g.windPivot.buffer != VK_NULL_HANDLE) != (g.windWeights.buffer != VK_NULL_HANDLE)) {
        context->message(MessageSeverity::Error, "%s: buffers.windPivot and buffers.windWeights are given together or not at all",
                         owner);
        return Result::InvalidArgument;
    }
    if (bake && (g.leafCount == 0 || g.leafCount >= (1u << 31))) {
        context->message(MessageSeverity::Error, "%s: buffers.leafCount %u must be in 1..2^31 - 1 (the leaf ids the bake counts)",
                         owner, g.leafCount);
        return Result::InvalidArgument;
    }
    if (g.maskLayer.buffer && !g.texcoord.buffer) {
        context->message(MessageSeverity::Error, "%s: buffers.maskLayer is given without buffers.texcoord (masks need texcoords)",
                         owner);
        return Result::InvalidArgument;
    }
    const uint32_t indexBytes = g.indexType == VK_INDEX_TYPE_UINT16 ? 2u : 4u;
    if (g.indexType != VK_INDEX_TYPE_UINT16 && g.indexType != VK_INDEX_TYPE_UINT32) {
        context->message(MessageSeverity::Error, "%s: buffers.indexType %d must be VK_INDEX_TYPE_UINT16 or UINT32", owner,
                         int(g.indexType));
        return Result::InvalidArgument;
    }
    if (!g.indexBuffer || g.indexCount == 0 || g.indexCount % 3 != 0 || g.indexOffset % indexBytes != 0) {
        context->message(MessageSeverity::Error,
                         "%s: buffers.indexBuffer must be set with indexCount a non-zero multiple of 3 (is %u) and "
                         "indexOffset a multiple of %u",
                         owner, g.indexCount, indexBytes);
        return Result::InvalidArgument;
    }
    if (!finiteBox(g.boundsMin, g.boundsMax)) {
        context->message(MessageSeverity::Error, "%s: buffers.boundsMin/boundsMax must be finite with min <= max", owner);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

namespace {

Result checkDesc(const Context* context, const FoliageMeshDesc& desc, const char* owner) {
    if (desc.source != GeometrySource::CpuArrays && desc.source != GeometrySource::HostBuffers) {
        context->message(MessageSeverity::Error, "%s: source %u is not a GeometrySource value", owner, uint32_t(desc.source));
        return Result::InvalidArgument;
    }
    if (desc.masks.alpha && !(desc.masks.cutoff >= 0.f && desc.masks.cutoff <= 1.f)) {
        context->message(MessageSeverity::Error, "%s: masks.cutoff %g is outside [0, 1]", owner, double(desc.masks.cutoff));
        return Result::InvalidArgument;
    }
    if (desc.leafGrowth && desc.source == GeometrySource::HostBuffers && !desc.buffers.leafCentre.buffer) {
        context->message(MessageSeverity::Error, "%s: leafGrowth with HostBuffers needs buffers.leafCentre (the leaf centres)", owner);
        return Result::InvalidArgument;
    }
    return desc.source == GeometrySource::HostBuffers ? checkHostGeometry(context, desc.buffers, owner, false) : Result::Success;
}

// True when some leaf drawn has transparency > 0 (its count weight differs from 1).
bool anyTranslucentLeaf(const GeometryDesc& geometry) {
    if (!geometry.leafTransparency) return false;
    for (uint32_t i = 0; i < geometry.leafCount; ++i)
        if (!(geometry.leafTransparency[i] <= 0.f)) return true;  // NaN counts as translucent: the upload clamps it
    return false;
}

constexpr VkBufferUsageFlags kLeafCentreUsage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

VkDeviceSize leafCentreBytes(const GeometryDesc& g) { return VkDeviceSize(g.vertexCount) * 3 * sizeof(float); }

// Each vertex's leaf centre: the mean of the vertices carrying its leaf id (a vertex of no leaf keeps
// its own position; its triangles are not drawn). *radius: the largest vertex distance from its centre.
void computeLeafCentres(const GeometryDesc& g, float* out, float* radius) {
    std::vector<glm::dvec4> sums(size_t(g.leafCount) + 1, glm::dvec4(0.0));
    for (uint32_t v = 0; v < g.vertexCount; ++v) {
        const uint32_t id = g.leafIds ? g.leafIds[v] : 0u;
        sums[id] += glm::dvec4(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2], 1.0);
    }
    double largest = 0.0;
    for (uint32_t v = 0; v < g.vertexCount; ++v) {
        const uint32_t id = g.leafIds ? g.leafIds[v] : 0u;
        const glm::dvec3 p(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]);
        const glm::dvec3 c = id > 0 ? glm::dvec3(sums[id]) / sums[id].w : p;
        for (int k = 0; k < 3; ++k) out[3 * v + k] = float(c[k]);
        if (id > 0) largest = std::max(largest, glm::length(p - glm::dvec3(out[3 * v], out[3 * v + 1], out[3 * v + 2])));
    }
    *radius = float(largest);
}

// CpuArrays with leafGrowth: the leaf-centre stream, in staging until the first record copies it.
Result createLeafCentres(FoliageMesh* mesh, const GeometryDesc& g) {
    const Context* context = mesh->context;
    const VkDeviceSize bytes = leafCentreBytes(g);
    Result r = createBuffer(context, bytes, kLeafCentreUsage, MemoryKind::DeviceLocal, "foliage mesh leaf centres", &mesh->leafCentres);
    if (r == Result::Success)
        r = createBuffer(context, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryKind::HostUpload, "foliage mesh leaf centre staging",
                         &mesh->leafCentreStaging);
    if (r != Result::Success) return r;
    try {
        computeLeafCentres(g, static_cast<float*>(mesh->leafCentreStaging.mapped), &mesh->leafRadius);
    } catch (const std::bad_alloc&) {
        context->message(MessageSeverity::Error, "foliage_mesh: out of host memory computing leaf centres");
        return Result::OutOfHostMemory;
    }
    return Result::Success;
}

// The mean of 1 - transparency over the leaves (1 without transparencies): the weight a stencil-
// counted leaf stands for (LightMapEncoding::Rg32fStencil, Rg16UnormStencil).
float meanOpacity(const GeometryDesc& geometry) {
    if (!geometry.leafTransparency || geometry.leafCount == 0) return 1.f;
    double sum = 0.0;
    for (uint32_t i = 0; i < geometry.leafCount; ++i) sum += 1.0 - std::clamp(double(geometry.leafTransparency[i]), 0.0, 1.0);
    return float(sum / double(geometry.leafCount));
}

// Fills the outline (LightMapFit::Foliage) from the triangles the light pass draws (every vertex a
// leaf, as geometry_upload keeps them; the geometry is already validated).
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

void destroyMesh(FoliageMesh* mesh) {
    const Context* context = mesh->context;
    destroyBuffer(context, &mesh->leafCentres);
    destroyBuffer(context, &mesh->leafCentreStaging);
    if (mesh->outline) hostDelete(context, mesh->outline);
    if (mesh->descriptorPool) context->vk.vkDestroyDescriptorPool(context->device(), mesh->descriptorPool, context->allocator());
    if (mesh->setLayout) context->vk.vkDestroyDescriptorSetLayout(context->device(), mesh->setLayout, context->allocator());
    destroyGeometryBuffers(context, &mesh->buffers);
    hostDelete(context, mesh);
}

Result createMaskDescriptor(FoliageMesh* mesh) {
    const Context* context = mesh->context;
    const VkDescriptorSetLayoutBinding binding{layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                               VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    Result r = createDescriptorSet(context, std::span(&binding, 1), "foliage mesh", &mesh->setLayout, &mesh->descriptorPool,
                                   &mesh->descriptorSet);
    if (r != Result::Success) return r;
    // The mask array always exists (1x1 opaque layer without masks), so the set is always complete.
    const VkDescriptorImageInfo maskInfo{mesh->buffers.maskSampler, mesh->buffers.masks.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    write.dstSet = mesh->descriptorSet;
    write.dstBinding = layout::kBindingAlphaMasks;
    write.descriptorCount = 1;
    write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    write.pImageInfo = &maskInfo;
    context->vk.vkUpdateDescriptorSets(context->device(), 1, &write, 0, nullptr);
    return Result::Success;
}

}  // namespace

Result queryFoliageMeshMemoryNamed(Context* context, const FoliageMeshDesc& desc, const char* owner,
                                   MemoryReport* report) noexcept {
    Result r = checkDesc(context, desc, owner);
    if (r != Result::Success) return r;
    if (desc.source == GeometrySource::HostBuffers) return queryMaskMemory(context, desc.masks, owner, report);
    r = queryGeometryMemory(context, desc.arrays, desc.masks, /*foliageOnly*/ true, owner, report);
    if (r == Result::Success && desc.leafGrowth) {
        const VkDeviceSize bytes = leafCentreBytes(desc.arrays);
        addMemoryEntry(report, "foliage_mesh.leaf_centres", bufferMemorySize(context, bytes, kLeafCentreUsage), false);
        addMemoryEntry(report, "foliage_mesh.leaf_centre_staging",
                       bufferMemorySize(context, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT), true);
    }
    return r;
}

Result queryFoliageMeshMemory(Context* context, const FoliageMeshDesc& desc, MemoryReport* outReport) noexcept {
    if (!context || !outReport) return Result::InvalidArgument;
    *outReport = {};
    return queryFoliageMeshMemoryNamed(context, desc, "foliage_mesh", outReport);
}

Result createFoliageMeshNamed(Context* context, const FoliageMeshDesc& desc, const char* owner, FoliageMesh** outMesh) noexcept {
    *outMesh = nullptr;
    Result r = checkDesc(context, desc, owner);
    if (r != Result::Success) return r;
    FoliageMesh* mesh = hostNewReported<FoliageMesh>(context, owner);
    if (!mesh) return Result::OutOfHostMemory;
    mesh->context = context;
    mesh->source = desc.source;
    mesh->maskCutoff = desc.masks.cutoff;
    if (desc.source == GeometrySource::CpuArrays) {
        r = createGeometryBuffers(context, desc.arrays, desc.masks, /*foliageOnly*/ true, owner, &mesh->buffers);
        mesh->format.alphaMasks = mesh->buffers.hasMasks;
        mesh->format.countWeighting = desc.forceCountWeighting || anyTranslucentLeaf(desc.arrays);
        mesh->format.leafGrowth = desc.leafGrowth;
        if (r == Result::Success && desc.leafGrowth) r = createLeafCentres(mesh, desc.arrays);
        mesh->indexCount = mesh->buffers.indexCount;
        mesh->hasWind = mesh->buffers.hasWind;
        mesh->windReach = mesh->buffers.windReach;
        std::memcpy(mesh->boundsMin, mesh->buffers.boundsMin, sizeof mesh->boundsMin);
        std::memcpy(mesh->boundsMax, mesh->buffers.boundsMax, sizeof mesh->boundsMax);
        mesh->meanOpacity = meanOpacity(desc.arrays);
        if (r == Result::Success) {
            mesh->outline = hostNew<FoliageOutline>(context);
            if (!mesh->outline) {
                context->message(MessageSeverity::Error, "%s: out of host memory for the foliage outline", owner);
                r = Result::OutOfHostMemory;
            } else {
                buildOutline(desc.arrays, mesh->boundsMin, mesh->boundsMax, mesh->outline);
            }
        }
    } else {
        const HostGeometryDesc& g = desc.buffers;
        r = createMaskBuffers(context, desc.masks, owner, &mesh->buffers);
        mesh->host = g;
        mesh->format.position = g.position.format;
        if (g.texcoord.buffer) mesh->format.texcoord = g.texcoord.format;
        if (g.maskLayer.buffer) mesh->format.maskLayer = g.maskLayer.format;
        if (g.opacity.buffer) mesh->format.opacity = g.opacity.format;
        if (g.leafCentre.buffer) mesh->format.leafCentre = g.leafCentre.format;
        mesh->format.leafGrowth = g.leafCentre.buffer != VK_NULL_HANDLE;
        mesh->leafRadius = g.leafCentre.buffer ? g.leafRadius : 0.f;
        if (g.windPivot.buffer) mesh->format.windPivot = g.windPivot.format, mesh->format.windWeights = g.windWeights.format;
        mesh->hasWind = g.windPivot.buffer != VK_NULL_HANDLE;
        mesh->format.alphaMasks = mesh->buffers.hasMasks && g.maskLayer.buffer;
        mesh->format.countWeighting = desc.forceCountWeighting || g.opacity.buffer;
        mesh->meanOpacityKnown = g.opacity.buffer == VK_NULL_HANDLE;
        mesh->indexCount = g.indexCount;
        mesh->indexType = g.indexType;
        std::memcpy(mesh->boundsMin, g.boundsMin, sizeof mesh->boundsMin);
        std::memcpy(mesh->boundsMax, g.boundsMax, sizeof mesh->boundsMax);
    }
    if (r == Result::Success) r = createMaskDescriptor(mesh);
    if (r != Result::Success) {
        destroyMesh(mesh);
        return r;
    }
    *outMesh = mesh;
    return Result::Success;
}

Result createFoliageMesh(Context* context, const FoliageMeshDesc& desc, FoliageMesh** outMesh) noexcept {
    if (!outMesh) return Result::InvalidArgument;
    *outMesh = nullptr;
    if (!context) return Result::InvalidArgument;
    return createFoliageMeshNamed(context, desc, "foliage_mesh", outMesh);
}

uint32_t foliageMeshIndexCount(const FoliageMesh* mesh) noexcept { return mesh ? mesh->indexCount : 0; }

void destroyFoliageMesh(FoliageMesh* mesh) noexcept {
    if (mesh) destroyMesh(mesh);
}

MeshVertexFormat drawFormat(const FoliageMesh* mesh, const WindDesc* wind) noexcept {
    MeshVertexFormat format = mesh->format;
    format.wind = mesh->hasWind && wind != nullptr;
    return format;
}

float windGrowth(const FoliageMesh* mesh, const WindDesc* wind) noexcept {
    return mesh->hasWind && wind ? mesh->windReach * wind::peakStrength(*wind) : 0.f;
}

void meshBounds(const FoliageMesh* mesh, const WindDesc* wind, float lo[3], float hi[3]) noexcept {
    const float grow = windGrowth(mesh, wind);
    for (int k = 0; k < 3; ++k) lo[k] = mesh->boundsMin[k] - grow, hi[k] = mesh->boundsMax[k] + grow;
}

void lightPassVertexInput(const MeshVertexFormat& format, VkVertexInputBindingDescription* bindings,
                          VkVertexInputAttributeDescription* attributes) noexcept {
    // Strides are dynamic (VK_DYNAMIC_STATE_VERTEX_INPUT_BINDING_STRIDE): the values here are ignored.
    // The wind inputs are described for every pipeline (declared by the one shader, unused when
    // kSpecWind is off), as the opacity is.
    for (uint32_t b = 0; b < layout::kLightPassVertexBindings; ++b)
        bindings[b] = {b, 0, b == layout::kVertexBindingInstance ? VK_VERTEX_INPUT_RATE_INSTANCE : VK_VERTEX_INPUT_RATE_VERTEX};
    // The leaf id is not read by this pass. The opacity stays described even for opaque foliage:
    // the SPIR-V interface still declares the input (one shader, specialised), and validation
    // requires every declared input to be provided. kSpecCountWeighting = false leaves the input
    // unused after specialisation, so the driver drops the fetch itself (docs/features.md).
    attributes[0] = {layout::kAttrPosition, layout::kVertexBindingPosition, format.position, 0};
    attributes[1] = {layout::kAttrTexcoord, layout::kVertexBindingTexcoord, format.texcoord, 0};
    attributes[2] = {layout::kAttrMaskLayer, layout::kVertexBindingMaskLayer, format.maskLayer, 0};
    attributes[3] = {layout::kAttrOpacity, layout::kVertexBindingOpacity, format.opacity, 0};
    for (uint32_t row = 0; row < 3; ++row)
        attributes[4 + row] = {layout::kAttrInstanceRow0 + row, layout::kVertexBindingInstance, VK_FORMAT_R32G32B32A32_SFLOAT,
                               16 * row};
    // Described for every mesh, as the opacity (kSpecLeafGrowth = false leaves it unread).
    attributes[7] = {layout::kAttrWindPivot, layout::kVertexBindingWindPivot, format.windPivot, 0};
    attributes[8] = {layout::kAttrWindWeights, layout::kVertexBindingWindWeights, format.windWeights, 0};
    attributes[9] = {layout::kAttrLeafCentre, layout::kVertexBindingLeafCentre, format.leafCentre, 0};
}

void recordFoliageMeshUpload(const Context* context, VkCommandBuffer cmd, FoliageMesh* mesh) noexcept {
    if (mesh->leafCentres.buffer && !mesh->leafCentresUploaded) {
        const VkBufferCopy copy{0, 0, mesh->leafCentres.size};
        context->vk.vkCmdCopyBuffer(cmd, mesh->leafCentreStaging.buffer, mesh->leafCentres.buffer, 1, &copy);
        mesh->leafCentresUploaded = true;
        // The geometry's first upload below ends with the copy -> vertex input barrier, which covers this copy too.
        if (mesh->buffers.uploaded)
            memoryBarrier(context, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                          VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT, VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT);
    }
    recordGeometryUpload(context, cmd, &mesh->buffers);
}

void bindMeshStreams(const Context* context, VkCommandBuffer cmd, const FoliageMesh* mesh, VkBuffer defaults,
                     VkBuffer instances, VkDeviceSize instanceOffset, VkDeviceSize instanceStride) noexcept {
    VkBuffer buffers[layout::kLightPassVertexBindings];
    VkDeviceSize offsets[layout::kLightPassVertexBindings], strides[layout::kLightPassVertexBindings];
    // Without leaf centres the (unread) stream is the constant one.
    buffers[layout::kVertexBindingLeafCentre] = defaults;
    offsets[layout::kVertexBindingLeafCentre] = 0;
    strides[layout::kVertexBindingLeafCentre] = 0;
    const uint32_t windBindings[2] = {layout::kVertexBindingWindPivot, layout::kVertexBindingWindWeights};
    for (int w = 0; w < 2; ++w) {  // no wind: the zero record of the constant stream
        buffers[windBindings[w]] = defaults;
        offsets[windBindings[w]] = layout::kDefaultsOffsetWind + 16 * w;
        strides[windBindings[w]] = 0;
    }
    if (mesh->source == GeometrySource::CpuArrays) {
        const VkDeviceSize packed[4] = {layout::kOffsetPosition, layout::kOffsetTexcoord, layout::kOffsetMaskLayer,
                                        layout::kOffsetOpacity};
        for (int s = 0; s < 4; ++s) {
            buffers[s] = mesh->buffers.vertices.buffer;
            offsets[s] = packed[s];
            strides[s] = layout::kVertexStride;
        }
        if (mesh->leafCentres.buffer) {
            buffers[layout::kVertexBindingLeafCentre] = mesh->leafCentres.buffer;
            strides[layout::kVertexBindingLeafCentre] = 3 * sizeof(float);
        }
        for (int w = 0; w < 2 && mesh->hasWind; ++w) {
            buffers[windBindings[w]] = mesh->buffers.vertices.buffer;
            offsets[windBindings[w]] = mesh->buffers.windOffset + 16 * w;
            strides[windBindings[w]] = sizeof(layout::WindVertex);
        }
    } else {
        if (mesh->host.leafCentre.buffer) {
            buffers[layout::kVertexBindingLeafCentre] = mesh->host.leafCentre.buffer;
            offsets[layout::kVertexBindingLeafCentre] = mesh->host.leafCentre.offset;
            strides[layout::kVertexBindingLeafCentre] = mesh->host.leafCentre.stride;
        }
        const HostVertexAttribute* streams[4] = {&mesh->host.position, &mesh->host.texcoord, &mesh->host.maskLayer,
                                                 &mesh->host.opacity};
        const VkDeviceSize fallback[4] = {0, layout::kDefaultsOffsetTexcoord, layout::kDefaultsOffsetMaskLayer,
                                          layout::kDefaultsOffsetOpacity};
        for (int s = 0; s < 4; ++s) {
            const bool present = streams[s]->buffer != VK_NULL_HANDLE;
            buffers[s] = present ? streams[s]->buffer : defaults;
            offsets[s] = present ? streams[s]->offset : fallback[s];
            strides[s] = present ? streams[s]->stride : 0;
        }
        const HostVertexAttribute* wind[2] = {&mesh->host.windPivot, &mesh->host.windWeights};
        for (int w = 0; w < 2 && mesh->hasWind; ++w) {
            buffers[windBindings[w]] = wind[w]->buffer;
            offsets[windBindings[w]] = wind[w]->offset;
            strides[windBindings[w]] = wind[w]->stride;
        }
    }
    buffers[layout::kVertexBindingInstance] = instances;
    offsets[layout::kVertexBindingInstance] = instanceOffset;
    strides[layout::kVertexBindingInstance] = instanceStride;
    context->vk.vkCmdBindVertexBuffers2(cmd, 0, layout::kLightPassVertexBindings, buffers, offsets, nullptr, strides);
    if (mesh->source == GeometrySource::CpuArrays)
        context->vk.vkCmdBindIndexBuffer(cmd, mesh->buffers.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    else
        context->vk.vkCmdBindIndexBuffer(cmd, mesh->host.indexBuffer, mesh->host.indexOffset, mesh->indexType);
}

}  // namespace canopy
