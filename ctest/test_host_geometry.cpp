// Engine-owned geometry (issue 14, item 1): the light pass and the bake read the host's VkBuffers in
// place, every attribute of canopy.h's HostGeometryDesc from one interleaved host vertex (position,
// R16G16_UNORM texcoord, R8_UINT mask layer, R16_SFLOAT opacity, leaf id, the two wind streams), the
// host writing them with a copy and recording the barrier canopy.h states before each record. The
// run checks validation and synchronization validation together; test_sync_hazard
// checks that the same frames WITHOUT the barrier are reported.
//   * the light map of a posed tree drawn from host buffers (wind applied by the light pass from the
//     host's wind streams; alpha masks through the host's texcoords and mask layers; the host's
//     opacities as count weights) against the ray caster on the CPU-posed geometry, texel-exact;
//   * the bake from host buffers: the same counts as the bake of the same geometry from CPU arrays,
//     then, re-recorded after the host wrote a posed copy into the same buffers, the counts of a bake
//     of the posed geometry (nothing re-created, nothing copied: no bake.vertices memory);
//   * refusals naming the field.
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>
#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <glm/glm.hpp>
#include <glm/gtc/packing.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "host_geometry_fixture.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "test_host.h"

using namespace canopy;
using reference::kIdentityTransform;
using reference::Transform34;
using test::kTransferConsumer;

namespace {

// The reference of what the light pass must draw: the CPU-posed vertices, the masked-out leaves
// dropped, the transparency the host's half-float opacity holds.
test::LeafMesh expectedLeaves(const test::HostTree& tree, const std::vector<glm::vec3>& posed) {
    test::LeafMesh m;
    m.leafCount = tree.leafCount;
    m.transparency.assign(tree.leafCount, 0.f);
    for (size_t v = 0; v < tree.vertices.size(); ++v) {
        m.positions.insert(m.positions.end(), {posed[v].x, posed[v].y, posed[v].z});
        m.leafIds.push_back(tree.vertices[v].leafId);
        if (tree.vertices[v].leafId > 0)
            m.transparency[tree.vertices[v].leafId - 1] = 1.f - glm::unpackHalf1x16(tree.vertices[v].opacity);
    }
    for (size_t t = 0; t < tree.indices.size(); t += 3)
        if (!tree.maskedOut(tree.indices[t]) && tree.vertices[tree.indices[t]].leafId > 0)
            m.indices.insert(m.indices.end(), tree.indices.begin() + t, tree.indices.begin() + t + 3);
    return m;
}

class HostGeometry : public test::ContextTest {};

}  // namespace

TEST_F(HostGeometry, EveryAttributeThroughTheLightPass) {
    host::VulkanHost* h = test::testHost();
    const test::HostTree tree = test::makeHostTree(250, 3, /*withOccluders*/ false);
    test::HostTreeBuffers buffers(*h, tree);
    WindDesc wind;
    wind.time = 4.2;
    wind.strength = 1.4f;
    wind.gust = 0.2f;
    FoliageMeshDesc desc;
    desc.source = GeometrySource::HostBuffers;
    desc.buffers = buffers.lightPassDesc(wind::peakStrength(wind));
    const uint8_t maskTexels[2] = {255, 0};  // u < 0.5 kept, u > 0.5 cut away
    desc.masks.alpha = maskTexels;
    desc.masks.width = 2;
    desc.masks.height = 1;
    desc.masks.layers = 1;
    FoliageMesh* rawMesh = nullptr;
    ASSERT_EQ(createFoliageMesh(context.get(), desc, &rawMesh), Result::Success);
    test::FoliageMeshPtr mesh(rawMesh);
    InstancedLightPassDesc passDesc;
    passDesc.width = passDesc.height = 96;
    passDesc.cascadeCount = 1;
    passDesc.maxInstances = 1;
    LightPass* rawPass = nullptr;
    ASSERT_EQ(createInstancedLightPass(context.get(), passDesc, &rawPass), Result::Success);
    test::LightPassPtr pass(rawPass);
    FoliageDraw draw;
    draw.mesh = mesh.get();
    draw.instanceCount = 1;
    draw.transforms = kIdentityTransform.data();
    LightPassFrame frame;
    frame.light.direction[0] = 0.25f, frame.light.direction[1] = -1.f, frame.light.direction[2] = 0.35f;
    frame.draws = &draw;
    frame.drawCount = 1;
    frame.wind = &wind;
    frame.consumer = kTransferConsumer;
    for (int f = 0; f < 2; ++f) {  // twice: the second frame's writes wait for the first frame's reads
        SCOPED_TRACE(testing::Message() << "frame " << f);
        wind.time = 4.2 + 0.5 * f;
        Result r = Result::VulkanError;
        ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
            buffers.recordWrite(cmd, tree.vertices, /*barrier*/ true);
            r = recordLightPassFrame(pass.get(), cmd, frame);
        }), VK_SUCCESS);
        ASSERT_EQ(r, Result::Success) << resultString(r);
        EXPECT_TRUE(lightPassFeatures(pass.get()).wind);
        test::compareAllLayers(expectedLeaves(tree, test::posedPositions(tree, wind)), {kIdentityTransform}, pass.get(),
                               test::readLayers(pass.get()), 150);
    }
}

namespace {

struct BakeCounts {
    std::vector<uint32_t> counts;
    BakeFraming framing{};
};

// Records `bake` after the host wrote `vertices` into its buffers (host source) or by itself.
BakeCounts recordAndRead(Bake* bake, uint32_t leafCount, const test::HostTreeBuffers* buffers,
                         const std::vector<test::HostVertex>* vertices) {
    host::VulkanHost* h = test::testHost();
    Result r = Result::VulkanError;
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
        if (buffers) buffers->recordWrite(cmd, *vertices, /*barrier*/ true);
        r = recordBake(bake, cmd);
    }), VK_SUCCESS);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    BakeCounts out;
    out.counts.assign(2 * size_t(leafCount), 0u);
    EXPECT_EQ(readBakeCounts(bake, out.counts.data(), out.counts.size()), Result::Success);
    out.framing = bakeFraming(bake);
    return out;
}

BakeCounts cpuBake(Context* context, const test::HostTree& tree, const std::vector<glm::vec3>& positions, uint32_t resolution) {
    const test::LeafMesh mesh = tree.cpuArrays(positions);
    const test::BakePtr bake = test::makeBake(context, {.geometry = mesh.desc(), .resolution = resolution});
    return recordAndRead(bake.get(), tree.leafCount, nullptr, nullptr);
}

}  // namespace

TEST_F(HostGeometry, BakeReadsHostBuffersInPlace) {
    host::VulkanHost* h = test::testHost();
    test::HostTree tree = test::makeHostTree(300, 8, /*withOccluders*/ true);
    WindDesc wind;
    wind.time = 2.5;
    wind.strength = 2.f;
    const std::vector<glm::vec3> rest = tree.restPositions(), posed = test::posedPositions(tree, wind);
    // Two degenerate occluder triangles at the corners of a box holding both poses: the CPU-array
    // bakes then frame exactly the box the host gives, so their counts are the reference bit for bit.
    tree.addBoundsMarkers(rest, posed);
    const std::vector<glm::vec3> restMarked = tree.restPositions(), posedMarked = test::posedPositions(tree, wind);
    test::HostTreeBuffers buffers(*h, tree);
    const BakeDesc desc{.source = GeometrySource::HostBuffers, .buffers = buffers.bakeDesc(), .resolution = 64};
    MemoryReport memory;
    ASSERT_EQ(queryBakeMemory(context.get(), desc, &memory), Result::Success);
    for (uint32_t i = 0; i < memory.count; ++i) {
        EXPECT_STRNE(memory.entries[i].name, "bake.vertices") << "host geometry is never copied";
        EXPECT_STRNE(memory.entries[i].name, "bake.indices");
    }
    const test::BakePtr bake = test::makeBake(context.get(), desc);
    ASSERT_TRUE(bake);

    const BakeCounts hostRest = recordAndRead(bake.get(), tree.leafCount, &buffers, &tree.vertices);
    const BakeCounts cpuRest = cpuBake(context.get(), tree, restMarked, 64);
    EXPECT_EQ(std::memcmp(&hostRest.framing, &cpuRest.framing, sizeof(BakeFraming)), 0) << "the same framing";
    EXPECT_EQ(hostRest.counts, cpuRest.counts) << "rest pose: host buffers and CPU arrays count alike";

    std::vector<test::HostVertex> moved = tree.vertices;
    for (size_t v = 0; v < moved.size(); ++v) std::memcpy(moved[v].position, &posedMarked[v], 12);
    const BakeCounts hostPosed = recordAndRead(bake.get(), tree.leafCount, &buffers, &moved);
    const BakeCounts cpuPosed = cpuBake(context.get(), tree, posedMarked, 64);
    EXPECT_EQ(hostPosed.counts, cpuPosed.counts) << "the posed copy written into the same buffers is what the bake counted";
    EXPECT_NE(hostPosed.counts, hostRest.counts) << "the pose changes the counts";
    size_t visible = 0;
    for (uint32_t c : hostPosed.counts) visible += c > 0;
    EXPECT_GT(visible, tree.leafCount / 2);
}

TEST_F(HostGeometry, RefusesBadDescriptionsByName) {
    host::VulkanHost* h = test::testHost();
    const test::HostTree tree = test::makeHostTree(20, 1, false);
    test::HostTreeBuffers buffers(*h, tree);
    struct Case {
        const char* name;
        void (*edit)(HostGeometryDesc&);
        bool bake;
        const char* expected;
    };
    const Case cases[] = {
        {"bake without leaf ids", [](HostGeometryDesc& g) { g.leafId = {}; }, true, "buffers.leafId"},
        {"bake without leaf count", [](HostGeometryDesc& g) { g.leafCount = 0; }, true, "leafCount"},
        {"leaf id as float", [](HostGeometryDesc& g) { g.leafId.format = VK_FORMAT_R32_SFLOAT; }, true, "buffers.leafId.format"},
        {"wind pivot without weights", [](HostGeometryDesc& g) { g.windWeights = {}; }, false, "windWeights"},
        {"wind weights as RGB", [](HostGeometryDesc& g) { g.windWeights.format = VK_FORMAT_R32G32B32_SFLOAT; }, false,
         "buffers.windWeights.format"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        test::clearCanopyMessages();
        HostGeometryDesc g = c.bake ? buffers.bakeDesc() : buffers.lightPassDesc(1.f);
        c.edit(g);
        Result r;
        if (c.bake) {
            Bake* bake = nullptr;
            r = createBake(context.get(), {.source = GeometrySource::HostBuffers, .buffers = g}, &bake);
            EXPECT_EQ(bake, nullptr);
        } else {
            FoliageMesh* mesh = nullptr;
            r = createFoliageMesh(context.get(), {.source = GeometrySource::HostBuffers, .buffers = g}, &mesh);
            EXPECT_EQ(mesh, nullptr);
        }
        EXPECT_EQ(r, Result::InvalidArgument);
        ASSERT_FALSE(test::canopyMessages().empty());
        EXPECT_NE(test::canopyMessages().back().find(c.expected), std::string::npos) << test::canopyMessages().back();
    }
}
