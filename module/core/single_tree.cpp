// The single-tree helper (canopy/single_tree.h), written over canopy.h's public calls only: no
// internal header is included, so everything it does a host can do with the same calls. One
// FoliageMesh from the CPU arrays, one frame pass (one layer, no camera, one CPU instance: the
// identity), a LightPassFrame rebuilt for every fit and record from the setters' state.
#include <canopy/single_tree.h>

#include <cmath>
#include <cstring>
#include <new>

namespace canopy {

struct SingleTreeLightPass {
    Context* context = nullptr;
    FoliageMesh* mesh = nullptr;
    LightPass* pass = nullptr;
    InstancedLightPassDesc passDesc;
    float direction[3] = {0.f, -1.f, 0.f};  // normalised
    WindDesc wind{};
    bool windSet = false;
    bool reuseUnchangedMap = false;
    bool mapStale = true;        // the next record must rasterise (light-map reuse)
    uint64_t earlierRasters = 0; // rasters of the passes resizeLightMap replaced
};

namespace {

// Row-major 3x4: the mesh is given in world space.
constexpr float kIdentityTransform[12] = {1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f};

InstancedLightPassDesc framePassDesc(const LightPassDesc& desc) {
    InstancedLightPassDesc out;
    out.width = desc.width;
    out.height = desc.height;
    out.cascadeCount = 1;
    out.maxInstances = 1;
    out.framesInFlight = kSingleTreeRecordsInFlight;
    out.lightType = LightType::Directional;
    out.init = desc.init;
    out.fit = desc.fit;
    out.encoding = desc.encoding;
    return out;
}

FoliageMeshDesc meshDesc(const LightPassDesc& desc) {
    FoliageMeshDesc out;
    out.source = GeometrySource::CpuArrays;
    out.arrays = desc.geometry;
    out.masks = desc.masks;
    out.forceCountWeighting = desc.forceCountWeighting;
    return out;
}

// The frame of the helper's state: its light and wind, its mesh once through the identity.
LightPassFrame frameOf(const SingleTreeLightPass* helper, const float direction[3], const WindDesc* wind, FoliageDraw* draw,
                       const ImageState& consumer) {
    *draw = {};
    draw->mesh = helper->mesh;
    draw->instanceCount = 1;
    draw->transforms = kIdentityTransform;
    LightPassFrame frame;
    frame.light.type = LightType::Directional;
    std::memcpy(frame.light.direction, direction, sizeof frame.light.direction);
    frame.draws = draw;
    frame.drawCount = 1;
    frame.wind = wind;
    frame.consumer = consumer;
    return frame;
}

const WindDesc* windOf(const SingleTreeLightPass* helper) { return helper->windSet ? &helper->wind : nullptr; }

// A new frame pass for `passDesc` with the helper's mesh prepared and its light fitted (the map's
// matrix valid before any record); null and the refusal on failure.
Result createFittedPass(SingleTreeLightPass* helper, const InstancedLightPassDesc& passDesc, LightPass** out) {
    *out = nullptr;
    LightPass* pass = nullptr;
    Result r = createInstancedLightPass(helper->context, passDesc, &pass);
    if (r == Result::Success) r = prepareLightPassMesh(pass, helper->mesh);
    FoliageDraw draw;
    if (r == Result::Success) r = fitLightPassFrame(pass, frameOf(helper, helper->direction, windOf(helper), &draw, {}));
    if (r != Result::Success) {
        destroyLightPass(pass);
        return r;
    }
    *out = pass;
    return Result::Success;
}

// Appends `from`'s entries to `into` (both within MemoryReport::kMaxEntries together).
void appendEntries(MemoryReport* into, const MemoryReport& from) {
    for (uint32_t i = 0; i < from.count && into->count < MemoryReport::kMaxEntries; ++i) into->entries[into->count++] = from.entries[i];
    into->totalBytes += from.totalBytes;
}

}  // namespace

Result queryLightPassMemory(Context* context, const LightPassDesc& desc, MemoryReport* outReport) noexcept {
    if (!context || !outReport) return Result::InvalidArgument;
    *outReport = {};
    MemoryReport mesh, pass;
    Result r = queryFoliageMeshMemory(context, meshDesc(desc), &mesh);
    if (r == Result::Success) r = queryInstancedLightPassMemory(context, framePassDesc(desc), &pass);
    if (r != Result::Success) return r;
    appendEntries(outReport, mesh);
    appendEntries(outReport, pass);
    return Result::Success;
}

Result createLightPass(Context* context, const LightPassDesc& desc, SingleTreeLightPass** outPass) noexcept {
    if (!outPass) return Result::InvalidArgument;
    *outPass = nullptr;
    if (!context) return Result::InvalidArgument;
    auto* helper = new (std::nothrow) SingleTreeLightPass;
    if (!helper) return Result::OutOfHostMemory;
    helper->context = context;
    helper->passDesc = framePassDesc(desc);
    helper->reuseUnchangedMap = desc.reuseUnchangedMap;
    Result r = createFoliageMesh(context, meshDesc(desc), &helper->mesh);
    if (r == Result::Success) r = createFittedPass(helper, helper->passDesc, &helper->pass);
    if (r != Result::Success) {
        destroyLightPass(helper);
        return r;
    }
    *outPass = helper;
    return Result::Success;
}

Result setLight(SingleTreeLightPass* pass, const DirectionalLight& light) noexcept {
    if (!pass) return Result::InvalidArgument;
    FoliageDraw draw;
    // The frame path validates the direction and names it when refused (nothing changes then).
    const Result r = fitLightPassFrame(pass->pass, frameOf(pass, light.direction, windOf(pass), &draw, {}));
    if (r != Result::Success) return r;
    const double length = std::sqrt(double(light.direction[0]) * light.direction[0] + double(light.direction[1]) * light.direction[1] +
                                    double(light.direction[2]) * light.direction[2]);
    float next[3];
    for (int k = 0; k < 3; ++k) next[k] = float(double(light.direction[k]) / length);
    // The same direction again changes nothing: the map recorded for it stays valid.
    if (std::memcmp(next, pass->direction, sizeof next) != 0) pass->mapStale = true;
    std::memcpy(pass->direction, next, sizeof next);
    return Result::Success;
}

Result setWind(SingleTreeLightPass* pass, const WindDesc* wind) noexcept {
    if (!pass) return Result::InvalidArgument;
    FoliageDraw draw;
    // The frame path checks the wind and names the field when refused (the previous wind stays).
    const Result r = fitLightPassFrame(pass->pass, frameOf(pass, pass->direction, wind, &draw, {}));
    if (r != Result::Success) return r;
    if (wind) pass->wind = *wind;
    pass->windSet = wind != nullptr;
    pass->mapStale = true;
    return Result::Success;
}

Result resizeLightMap(SingleTreeLightPass* pass, uint32_t width, uint32_t height) noexcept {
    if (!pass) return Result::InvalidArgument;
    InstancedLightPassDesc sized = pass->passDesc;
    sized.width = width;
    sized.height = height;
    LightPass* replacement = nullptr;
    const Result r = createFittedPass(pass, sized, &replacement);
    if (r != Result::Success) return r;
    pass->earlierRasters += lightPassRasterCount(pass->pass);
    destroyLightPass(pass->pass);
    pass->pass = replacement;
    pass->passDesc = sized;
    pass->mapStale = true;
    return Result::Success;
}

Result recordLightPass(SingleTreeLightPass* pass, VkCommandBuffer cmd, const ImageState& consumer) noexcept {
    if (!pass || !cmd) return Result::InvalidArgument;
    FoliageDraw draw;
    LightPassFrame frame = frameOf(pass, pass->direction, windOf(pass), &draw, consumer);
    frame.keepMap = pass->reuseUnchangedMap && !pass->mapStale && lightPassRasterCount(pass->pass) > 0;
    const Result r = recordLightPassFrame(pass->pass, cmd, frame);
    if (r == Result::Success) pass->mapStale = false;
    return r;
}

LightMapInfo lightMapInfo(const SingleTreeLightPass* pass) noexcept {
    LightMapInfo info{};
    if (!pass) return info;
    const LightCascadesInfo cascades = lightCascadesInfo(pass->pass);
    info.image = cascades.image;
    info.view = cascades.layerViews[0];
    info.sampler = cascades.sampler;
    info.layout = cascades.layout;
    info.extent = cascades.extent;
    std::memcpy(info.worldToLight, cascades.cascades[0].worldToLight, sizeof info.worldToLight);
    std::memcpy(info.lightDirection, pass->direction, sizeof info.lightDirection);
    info.encoding = cascades.encoding;
    info.format = cascades.format;
    info.countScale = cascades.countScale;
    info.countImage = cascades.countImage;
    info.countView = cascades.countLayerViews[0];
    info.countFormat = cascades.countFormat;
    return info;
}

Result readLightPassTiming(const SingleTreeLightPass* pass, double* outNs) noexcept {
    if (!pass) return Result::InvalidArgument;
    return readLightPassTiming(pass->pass, outNs);
}

void invalidateLightMap(SingleTreeLightPass* pass) noexcept {
    if (pass) pass->mapStale = true;
}

uint64_t lightPassRasterCount(const SingleTreeLightPass* pass) noexcept {
    return pass ? pass->earlierRasters + lightPassRasterCount(pass->pass) : 0;
}

LightPassFeatures lightPassFeatures(const SingleTreeLightPass* pass) noexcept {
    if (!pass) return {false, false, false, false};
    return lightPassFeatures(pass->pass);
}

void destroyLightPass(SingleTreeLightPass* pass) noexcept {
    if (!pass) return;
    destroyLightPass(pass->pass);
    destroyFoliageMesh(pass->mesh);
    delete pass;
}

}  // namespace canopy
