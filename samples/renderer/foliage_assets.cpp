#include "foliage_assets.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace canopy::render {

namespace {

// The packed arrays of the primitives of one asset, cut out of the whole scene's packing (leaf ids
// stay the scene's, so the transparency table is the scene's too).
struct AssetArrays {
    std::vector<float> positions, texcoords, wind;  // wind: 8 floats per vertex (WindVertex) when posed
    std::vector<uint32_t> leafIds, maskLayers, indices;
};

void appendPrimitive(const scene::CanopyGeometry& g, uint32_t firstVertex, uint32_t vertexCount, uint32_t firstIndex,
                     uint32_t indexCount, AssetArrays* out) {
    const uint32_t base = uint32_t(out->leafIds.size());
    out->positions.insert(out->positions.end(), g.positions.begin() + 3 * firstVertex,
                          g.positions.begin() + 3 * (firstVertex + vertexCount));
    out->texcoords.insert(out->texcoords.end(), g.texcoords.begin() + 2 * firstVertex,
                          g.texcoords.begin() + 2 * (firstVertex + vertexCount));
    out->leafIds.insert(out->leafIds.end(), g.leafIds.begin() + firstVertex, g.leafIds.begin() + firstVertex + vertexCount);
    out->maskLayers.insert(out->maskLayers.end(), g.maskLayers.begin() + firstVertex,
                           g.maskLayers.begin() + firstVertex + vertexCount);
    for (uint32_t i = firstIndex; i < firstIndex + indexCount; ++i) out->indices.push_back(g.indices[i] - firstVertex + base);
}

// The primitive's wind records (one per vertex, buildCanopyGeometry keeps the primitive's vertex order).
void appendWind(const std::vector<layout::WindVertex>& records, uint32_t vertexCount, AssetArrays* out) {
    static_assert(sizeof(layout::WindVertex) == 8 * sizeof(float));
    const size_t at = out->wind.size();
    out->wind.resize(at + 8 * size_t(vertexCount), 0.f);
    std::memcpy(out->wind.data() + at, records.data(), std::min<size_t>(records.size(), vertexCount) * sizeof(layout::WindVertex));
}

}  // namespace

GeometryDesc foliageArrays(const std::vector<float>& positions, const std::vector<float>& texcoords, const std::vector<uint32_t>& leafIds,
                           const std::vector<uint32_t>& maskLayers, const std::vector<uint32_t>& indices, uint32_t leafCount,
                           const float* leafTransparency) {
    GeometryDesc d;
    d.positions = positions.data();
    d.texcoords = texcoords.data();
    d.leafIds = leafIds.data();
    d.maskLayers = maskLayers.data();
    d.vertexCount = uint32_t(leafIds.size());
    d.indices = indices.data();
    d.indexCount = uint32_t(indices.size());
    d.leafCount = leafCount;
    d.leafTransparency = leafTransparency;
    return d;
}

FoliageAssets::FoliageAssets(Context* context, const scene::Scene& scene, const PackedScene& packed, bool forceCountWeighting,
                             const scene::SceneWind* wind, bool leafGrowth, bool opaqueLamina, FeatureReport* report,
                             const std::string* messages) {
    scene::CanopyGeometry g = scene::buildCanopyGeometry(scene, false, 256);
    if (opaqueLamina) std::fill(g.leafTransparency.begin(), g.leafTransparency.end(), 0.f);
    // Asset k + 1 = instance set k; asset 0 = the world-space foliage.
    const size_t assetCount = scene.instanceSets.size() + 1;
    std::vector<AssetArrays> arrays(assetCount);
    uint32_t firstIndex = 0;
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& prim = scene.primitives[p];
        if (g.primitiveFirstVertex[p] == kNoMask) continue;
        const uint32_t indexCount = uint32_t(prim.indices.size());
        const size_t asset = prim.instanceSet >= 0 && size_t(prim.instanceSet) < scene.instanceSets.size() ? size_t(prim.instanceSet) + 1 : 0;
        appendPrimitive(g, g.primitiveFirstVertex[p], uint32_t(prim.positions.size()), firstIndex, indexCount, &arrays[asset]);
        if (wind && p < wind->primitives.size()) appendWind(wind->primitives[p], uint32_t(prim.positions.size()), &arrays[asset]);
        firstIndex += indexCount;
    }
    for (size_t a = 0; a < assetCount; ++a) {
        AssetArrays& arr = arrays[a];
        // An instance set's placements are counted from the renderer's records: the scene's transforms
        // may be released once those are written (SceneRenderer::createReleasingTransforms).
        const bool instanced = a > 0;
        const uint32_t placements = instanced ? setInstanceCount(packed, a - 1) : 1u;
        if (arr.indices.empty() || placements == 0) continue;
        FoliageMeshDesc desc;
        desc.arrays = foliageArrays(arr.positions, arr.texcoords, arr.leafIds, arr.maskLayers, arr.indices, g.leafCount, g.leafTransparency.data());
        desc.arrays.wind = wind ? arr.wind.data() : nullptr;
        desc.masks = g.masks();
        desc.forceCountWeighting = forceCountWeighting;
        desc.leafGrowth = leafGrowth && a > 0;
        const std::string label = a == 0 ? std::string("world-space foliage") : scene.instanceSets[a - 1].name;
        MemoryReport memory;
        if (queryFoliageMeshMemory(context, desc, &memory) == Result::Success)
            for (uint32_t i = 0; i < memory.count; ++i)
                report->resources.push_back({"canopy." + std::string(memory.entries[i].name) + " (" + label + ")",
                                             uint64_t(memory.entries[i].bytes)});
        FoliageMesh* mesh = nullptr;
        if (createFoliageMesh(context, desc, &mesh) != Result::Success)
            throw std::runtime_error("canopy::createFoliageMesh refused " + label + ": " + *messages);
        meshes_.push_back(mesh);
        // The transforms are the renderer's instance records, read in place (their rows, 48-byte
        // records): a forest's placements are not copied again for Canopy. Record 0 is the identity.
        const uint32_t first = instanced ? packed.setFirstInstance[a - 1] : 0;
        FoliageDraw draw;
        draw.mesh = mesh;
        draw.instanceCount = placements;
        draw.transforms = &packed.instances[first].rows[0].x;
        draw.transformStride = uint32_t(sizeof(InstanceRecord));
        instances_ += draw.instanceCount;
        draws_.push_back(draw);
        drawSets_.push_back(int(a) - 1);
        countWeighting_ = countWeighting_ || forceCountWeighting ||
                          std::any_of(arr.leafIds.begin(), arr.leafIds.end(), [&](uint32_t id) {
                              return id > 0 && id <= g.leafCount && g.leafTransparency[id - 1] > 0.f;
                          });
        alphaMasks_ = alphaMasks_ || std::any_of(arr.maskLayers.begin(), arr.maskLayers.end(),
                                                 [](uint32_t layer) { return layer != kNoMask; });
    }
}

uint32_t FoliageAssets::assignSelfShadowSlots() {
    uint32_t slots = 0;
    for (size_t d = 0; d < draws_.size(); ++d) {
        const int set = drawSets_[d];
        if (set < 0 || uint32_t(set) >= kMaxSelfShadowAssets) continue;
        draws_[d].selfShadowSlot = uint32_t(set);
        slots = std::max(slots, uint32_t(set) + 1);
    }
    return slots;
}

FoliageAssets::~FoliageAssets() {
    for (FoliageMesh* m : meshes_) destroyFoliageMesh(m);
}

}  // namespace canopy::render
