// A tree in the host's own interleaved vertex layout, in host VkBuffers the host writes with a copy
// (the engine-owned geometry of canopy.h's HostGeometryDesc): shared by test_host_geometry (the
// light pass and the bake reading them, validation and synchronization validation clean) and
// test_sync_hazard (the same frames without the host's barrier must be reported).
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "leaf_fixtures.h"
#include "vulkan_host.h"

namespace canopy::test {

// The host's vertex: 56 bytes, every attribute Canopy can read, at the offsets of its own choosing.
struct HostVertex {
    float position[3];     // 0   R32G32B32_SFLOAT
    uint16_t texcoord[2];  // 12  R16G16_UNORM
    uint8_t maskLayer;     // 16  R8_UINT
    uint8_t unused;
    uint16_t opacity;      // 18  R16_SFLOAT (1 - transparency)
    uint32_t leafId;       // 20  R32_UINT (0 = occluder)
    float windPivot[4];    // 24  R32G32B32A32_SFLOAT (canopy_layouts.h WindVertex::pivot)
    float windWeights[4];  // 40  R32G32B32A32_SFLOAT
};
static_assert(sizeof(HostVertex) == 56);

struct HostTree {
    std::vector<HostVertex> vertices;
    std::vector<uint16_t> indices;  // UINT16 triangle list
    uint32_t leafCount = 0;

    std::vector<glm::vec3> restPositions() const;
    // Leaves whose texcoord falls on the cut-away half of the 2x1 test mask (u > 0.5).
    bool maskedOut(uint32_t vertex) const { return vertices[vertex].texcoord[0] > 32768; }
    // The same geometry as CPU arrays at `positions` (leaf ids and indices; no masks, opaque).
    LeafMesh cpuArrays(const std::vector<glm::vec3>& positions) const;
    // Two degenerate occluder triangles at the corners of a box holding both poses (grown by 1%):
    // a bake of the CPU arrays then frames exactly the box a host-buffer bake is given.
    void addBoundsMarkers(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b);
};

// A procedural tree (no ground) with its wind weights; foliage only, or with the trunk and branches
// as occluders (the bake set). Every leaf has its own opacity; one leaf in three sits on the
// cut-away half of the test mask.
HostTree makeHostTree(uint32_t leaves, uint32_t seed, bool withOccluders);
// The CPU twin's pose of every vertex (object space = world, identity rows).
std::vector<glm::vec3> posedPositions(const HostTree& tree, const WindDesc& wind);

// Device-local vertex and index buffers (VERTEX / INDEX usage) and a staging buffer.
class HostTreeBuffers {
public:
    HostTreeBuffers(host::VulkanHost& host, const HostTree& tree);
    ~HostTreeBuffers();
    HostTreeBuffers(const HostTreeBuffers&) = delete;
    HostTreeBuffers& operator=(const HostTreeBuffers&) = delete;

    // The light pass's view of the buffers (no leaf id), bounds grown by the wind's reach at
    // `peakStrength` (the host's duty: they enclose every pose it draws).
    HostGeometryDesc lightPassDesc(float peakStrength) const;
    // The bake's view (position and leaf id; no texcoord, mask layer, opacity or wind), bounds of the vertices.
    HostGeometryDesc bakeDesc() const;
    // The host's write of `vertices` (same count) and the indices: an execution dependency on the
    // previous record's vertex reads, the copy, then -- when `barrier` -- canopy.h's barrier.
    void recordWrite(VkCommandBuffer cmd, const std::vector<HostVertex>& vertices, bool barrier) const;

private:
    host::VulkanHost& host_;
    const HostTree& tree_;
    host::HostBuffer vertices_{}, indices_{}, staging_{};
};

}  // namespace canopy::test
