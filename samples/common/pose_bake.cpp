#include "pose_bake.h"

#include <canopy/canopy_layouts.h>
#include <canopy/wind.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace canopy::render {

namespace {

void collect(MessageSeverity, const char* message, void* user) {
    auto* text = static_cast<std::string*>(user);
    if (!text->empty()) *text += "; ";
    *text += message;
}

double msSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The host's vertex layout for the bake: Canopy's packed vertex (position, texcoord, leaf id, mask layer).
HostVertexAttribute attribute(VkBuffer buffer, uint32_t offset, VkFormat format) {
    return {buffer, offset, layout::kVertexStride, format};
}

}  // namespace

std::unique_ptr<PoseBaker> PoseBaker::create(host::VulkanHost& host, const scene::Scene& rest, const scene::SceneBakeSettings& settings,
                                             const WindDesc& peak, std::string* error) {
    std::unique_ptr<PoseBaker> baker(new PoseBaker(host));
    baker->rest_ = rest;
    baker->settings_ = settings;
    baker->weights_ = scene::computeWindWeights(rest);
    baker->geometry_ = scene::buildCanopyGeometry(rest, /*includeOccluders*/ true, settings.maskSize);
    scene::attachWind(baker->geometry_, rest, baker->weights_);
    if (createContext(host.contextDesc(collect, &baker->messages_), &baker->context_) != Result::Success) {
        *error = "canopy::createContext: " + baker->messages_;
        return nullptr;
    }
    if (!baker->createBuffers(peak, error)) return nullptr;
    if (Result r = createBake(baker->context_, baker->desc_, &baker->bake_); r != Result::Success) {
        *error = std::string("canopy::createBake (host buffers): ") + resultString(r) + ": " + baker->messages_;
        return nullptr;
    }
    return baker;
}

PoseBaker::~PoseBaker() {
    vkDeviceWaitIdle(host_.device());
    destroyBake(bake_);
    destroyContext(context_);
    host_.destroy(vertices_);
    host_.destroy(indices_);
    host_.destroy(staging_);
}

bool PoseBaker::createBuffers(const WindDesc& peak, std::string* error) {
    const size_t n = geometry_.positions.size() / 3;
    if (n == 0 || geometry_.leafCount == 0) return (*error = "the scene has no foliage to bake"), false;
    const VkDeviceSize vertexBytes = n * layout::kVertexStride, indexBytes = geometry_.indices.size() * 4;
    vertices_ = host_.createBuffer(vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    indices_ = host_.createBuffer(indexBytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    staging_ = host_.createBuffer(vertexBytes + indexBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    HostGeometryDesc& g = desc_.buffers;
    g.position = attribute(vertices_.buffer, layout::kOffsetPosition, VK_FORMAT_R32G32B32_SFLOAT);
    g.texcoord = attribute(vertices_.buffer, layout::kOffsetTexcoord, VK_FORMAT_R32G32_SFLOAT);
    g.leafId = attribute(vertices_.buffer, layout::kOffsetLeafId, VK_FORMAT_R32_UINT);
    g.maskLayer = attribute(vertices_.buffer, layout::kOffsetMaskLayer, VK_FORMAT_R32_UINT);
    g.leafCount = geometry_.leafCount;
    g.indexBuffer = indices_.buffer;
    g.indexCount = uint32_t(geometry_.indices.size());
    // Every pose inside: the rest box grown by the largest displacement at the peak strength.
    float reach = 0.f;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (size_t v = 0; v < n; ++v) {
        const float* w = &geometry_.wind[8 * v];
        const glm::vec3 p(geometry_.positions[3 * v], geometry_.positions[3 * v + 1], geometry_.positions[3 * v + 2]);
        reach = std::max(reach, wind::displacementBound(p, glm::vec4(w[0], w[1], w[2], w[3]), glm::vec4(w[4], w[5], w[6], w[7]),
                                                        wind::peakStrength(peak)));
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    for (int k = 0; k < 3; ++k) g.boundsMin[k] = lo[k] - reach, g.boundsMax[k] = hi[k] + reach;
    desc_.source = GeometrySource::HostBuffers;
    desc_.masks = geometry_.masks();
    desc_.resolution = settings_.resolution;
    desc_.supersample = settings_.supersample;
    // The packed vertices without positions, and the indices, once into staging.
    auto* packed = static_cast<layout::PackedVertex*>(staging_.mapped);
    for (size_t v = 0; v < n; ++v) {
        layout::PackedVertex pv{};
        std::memcpy(pv.texcoord, &geometry_.texcoords[2 * v], sizeof pv.texcoord);
        pv.leafId = geometry_.leafIds[v];
        pv.maskLayer = geometry_.maskLayers[v];
        std::memcpy(packed + v, &pv, sizeof pv);
    }
    std::memcpy(static_cast<uint8_t*>(staging_.mapped) + vertexBytes, geometry_.indices.data(), indexBytes);
    return true;
}

bool PoseBaker::bake(const WindDesc& wind, scene::Scene* posed, scene::SceneBakeResult* result, PoseBakeTiming* timing,
                     std::string* error) {
    const auto start = std::chrono::steady_clock::now();
    PoseBakeTiming t;
    *posed = scene::poseScene(rest_, weights_, wind);
    // The posed positions into the host's vertices, in buildCanopyGeometry's order.
    auto* packed = static_cast<layout::PackedVertex*>(staging_.mapped);
    for (size_t pi = 0; pi < posed->primitives.size(); ++pi) {
        const uint32_t first = geometry_.primitiveFirstVertex[pi];
        if (first == kNoMask) continue;
        const std::vector<glm::vec3>& positions = posed->primitives[pi].positions;
        for (size_t v = 0; v < positions.size(); ++v) std::memcpy(packed[first + v].position, &positions[v], 12);
    }
    t.poseMs = msSince(start);
    const VkDeviceSize vertexBytes = (geometry_.positions.size() / 3) * layout::kVertexStride;
    Result recorded = Result::Success;
    const VkResult vr = host_.submitAndWait([&](VkCommandBuffer cmd) {
        // canopy.h: the previous bake's reads before the write, the write before Canopy's reads.
        host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT, VK_ACCESS_2_NONE,
                            VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
        const VkBufferCopy vertexCopy{0, 0, vertexBytes}, indexCopy{vertexBytes, 0, indices_.size};
        vkCmdCopyBuffer(cmd, staging_.buffer, vertices_.buffer, 1, &vertexCopy);
        vkCmdCopyBuffer(cmd, staging_.buffer, indices_.buffer, 1, &indexCopy);
        host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                            VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT,
                            VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_INDEX_READ_BIT);
        recorded = recordBake(bake_, cmd);
    });
    if (vr != VK_SUCCESS || recorded != Result::Success) return (*error = "the pose's bake failed: " + messages_), false;
    std::vector<uint32_t> counts(2 * size_t(geometry_.leafCount));
    if (readBakeCounts(bake_, counts.data(), counts.size()) != Result::Success) return (*error = "readBakeCounts: " + messages_), false;
    double rasterNs = 0, countNs = 0;
    readBakeTimings(bake_, &rasterNs, &countNs);
    const auto eq3 = std::chrono::steady_clock::now();
    if (scene::ambientFromCounts(*posed, geometry_, counts, bakeFraming(bake_), settings_, result, error) != Result::Success) return false;
    t.eq3Ms = msSince(eq3);
    t.gpuRasterMs = rasterNs * 1e-6;
    t.gpuCountMs = countNs * 1e-6;
    t.wallMs = msSince(start);
    if (timing) *timing = t;
    return true;
}

}  // namespace canopy::render
