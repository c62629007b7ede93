#include "host_geometry_fixture.h"

#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <glm/gtc/packing.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace canopy::test {

std::vector<glm::vec3> HostTree::restPositions() const {
    std::vector<glm::vec3> out(vertices.size());
    for (size_t v = 0; v < vertices.size(); ++v) std::memcpy(&out[v], vertices[v].position, 12);
    return out;
}

LeafMesh HostTree::cpuArrays(const std::vector<glm::vec3>& positions) const {
    LeafMesh m;
    m.leafCount = leafCount;
    for (size_t v = 0; v < vertices.size(); ++v) {
        m.positions.insert(m.positions.end(), {positions[v].x, positions[v].y, positions[v].z});
        m.texcoords.insert(m.texcoords.end(), {0.f, 0.f});
        m.leafIds.push_back(vertices[v].leafId);
    }
    m.indices.assign(indices.begin(), indices.end());
    return m;
}

void HostTree::addBoundsMarkers(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const auto* set : {&a, &b})
        for (const glm::vec3& p : *set) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const glm::vec3 grow = 0.01f * (hi - lo);
    for (const glm::vec3& corner : {lo - grow, hi + grow}) {
        HostVertex marker{};
        std::memcpy(marker.position, &corner, 12);
        std::memcpy(marker.windPivot, &corner, 12);  // zero weights: never moved by the wind
        const uint16_t first = uint16_t(vertices.size());
        for (int k = 0; k < 3; ++k) vertices.push_back(marker);
        indices.insert(indices.end(), {first, uint16_t(first + 1), uint16_t(first + 2)});
    }
}

HostTree makeHostTree(uint32_t leaves, uint32_t seed, bool withOccluders) {
    scene::ProceduralTreeParams params;
    params.leafCount = leaves;
    params.seed = seed;
    params.ground = false;
    const scene::Scene s = scene::makeProceduralTree(params);
    scene::CanopyGeometry g = scene::buildCanopyGeometry(s, withOccluders);
    scene::attachWind(g, s, scene::computeWindWeights(s));
    HostTree tree;
    tree.leafCount = g.leafCount;
    const size_t n = g.positions.size() / 3;
    tree.vertices.resize(n);
    for (size_t v = 0; v < n; ++v) {
        HostVertex& x = tree.vertices[v];
        std::memcpy(x.position, &g.positions[3 * v], 12);
        const uint32_t id = g.leafIds[v];
        x.leafId = id;
        x.texcoord[0] = uint16_t(std::lround(65535.0 * (id % 3 == 0 ? 0.75 : 0.25)));
        x.texcoord[1] = 32768;
        x.maskLayer = 0;
        x.opacity = uint16_t(glm::packHalf1x16(1.f - (0.1f + 0.8f * float((id * 37u) % 100u) / 100.f)));
        std::memcpy(x.windPivot, &g.wind[8 * v], 16);
        std::memcpy(x.windWeights, &g.wind[8 * v + 4], 16);
    }
    tree.indices.assign(g.indices.begin(), g.indices.end());
    return tree;
}

std::vector<glm::vec3> posedPositions(const HostTree& tree, const WindDesc& desc) {
    const layout::WindFrame frame = wind::frameBlock(desc);
    const glm::vec3 dir = wind::objectDirection(glm::vec4(1, 0, 0, 0), glm::vec4(0, 1, 0, 0), glm::vec4(0, 0, 1, 0),
                                                glm::vec3(frame.direction));
    std::vector<glm::vec3> out = tree.restPositions();
    for (size_t v = 0; v < out.size(); ++v) {
        glm::vec4 pivot, weights;
        std::memcpy(&pivot, tree.vertices[v].windPivot, 16);
        std::memcpy(&weights, tree.vertices[v].windWeights, 16);
        out[v] = wind::pose(out[v], pivot, weights, dir, frame.direction.w, frame.phases);
    }
    return out;
}

HostTreeBuffers::HostTreeBuffers(host::VulkanHost& host, const HostTree& tree) : host_(host), tree_(tree) {
    const VkDeviceSize vertexBytes = tree.vertices.size() * sizeof(HostVertex), indexBytes = tree.indices.size() * 2;
    // 4 bytes ahead of the indices: the description's indexOffset is exercised too.
    vertices_ = host.createBuffer(vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    indices_ = host.createBuffer(indexBytes + 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    staging_ = host.createBuffer(vertexBytes + indexBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
}

HostTreeBuffers::~HostTreeBuffers() {
    host_.destroy(vertices_);
    host_.destroy(indices_);
    host_.destroy(staging_);
}

namespace {

HostVertexAttribute attribute(VkBuffer buffer, size_t offset, VkFormat format) {
    return {buffer, VkDeviceSize(offset), uint32_t(sizeof(HostVertex)), format};
}

}  // namespace

HostGeometryDesc HostTreeBuffers::lightPassDesc(float peakStrength) const {
    HostGeometryDesc g;
    g.position = attribute(vertices_.buffer, offsetof(HostVertex, position), VK_FORMAT_R32G32B32_SFLOAT);
    g.texcoord = attribute(vertices_.buffer, offsetof(HostVertex, texcoord), VK_FORMAT_R16G16_UNORM);
    g.maskLayer = attribute(vertices_.buffer, offsetof(HostVertex, maskLayer), VK_FORMAT_R8_UINT);
    g.opacity = attribute(vertices_.buffer, offsetof(HostVertex, opacity), VK_FORMAT_R16_SFLOAT);
    g.windPivot = attribute(vertices_.buffer, offsetof(HostVertex, windPivot), VK_FORMAT_R32G32B32A32_SFLOAT);
    g.windWeights = attribute(vertices_.buffer, offsetof(HostVertex, windWeights), VK_FORMAT_R32G32B32A32_SFLOAT);
    g.indexBuffer = indices_.buffer;
    g.indexOffset = 4;
    g.indexType = VK_INDEX_TYPE_UINT16;
    g.indexCount = uint32_t(tree_.indices.size());
    float reach = 0.f;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const HostVertex& v : tree_.vertices) {
        glm::vec3 p;
        glm::vec4 pivot, weights;
        std::memcpy(&p, v.position, 12);
        std::memcpy(&pivot, v.windPivot, 16);
        std::memcpy(&weights, v.windWeights, 16);
        reach = std::max(reach, wind::displacementBound(p, pivot, weights, peakStrength));
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    for (int k = 0; k < 3; ++k) g.boundsMin[k] = lo[k] - reach, g.boundsMax[k] = hi[k] + reach;
    return g;
}

HostGeometryDesc HostTreeBuffers::bakeDesc() const {
    HostGeometryDesc g = lightPassDesc(0.f);
    g.texcoord = g.maskLayer = g.opacity = g.windPivot = g.windWeights = {};
    g.leafId = attribute(vertices_.buffer, offsetof(HostVertex, leafId), VK_FORMAT_R32_UINT);
    g.leafCount = tree_.leafCount;
    return g;
}

void HostTreeBuffers::recordWrite(VkCommandBuffer cmd, const std::vector<HostVertex>& vertices, bool barrier) const {
    const VkDeviceSize vertexBytes = vertices.size() * sizeof(HostVertex), indexBytes = tree_.indices.size() * 2;
    std::memcpy(staging_.mapped, vertices.data(), vertexBytes);
    std::memcpy(static_cast<uint8_t*>(staging_.mapped) + vertexBytes, tree_.indices.data(), indexBytes);
    // canopy.h: before writing again, the previous record's vertex and index reads must be done.
    host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT, VK_ACCESS_2_NONE,
                        VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
    const VkBufferCopy vertexCopy{0, 0, vertexBytes}, indexCopy{vertexBytes, 4, indexBytes};
    vkCmdCopyBuffer(cmd, staging_.buffer, vertices_.buffer, 1, &vertexCopy);
    vkCmdCopyBuffer(cmd, staging_.buffer, indices_.buffer, 1, &indexCopy);
    // canopy.h: the host's writes -> Canopy's vertex and index reads.
    if (barrier)
        host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                            VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT,
                            VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_INDEX_READ_BIT);
}

}  // namespace canopy::test
