// Instanced foliage and cascaded light maps (createFoliageMesh, createInstancedLightPass,
// recordLightPassFrame) against the independent CPU ray caster for instanced scenes
// (ctest/reference/instanced_scene.h): for every texel centre of every cascade layer, a ray along
// the light built from the matrix lightCascadesInfo returns (inverted here in double) gives the
// nearest and farthest leaf depth and the opacity-weighted leaf count over every instance; the
// decoded layer must match, as the single-tree test does (texel centres within the rasteriser's
// vertex snap of an edge excluded). Plus: a second instance is the first moved by whole texels;
// host-buffer geometry and transforms with the host's barriers; memory per asset and per
// instance; per-cascade culling; the shading include's cascade choice; refusals; zero, negative
// and huge scales; 10,000 instances 1e4 m from the origin; a camera inside a crown.
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include "cascade_eval_comp.h"
#include "cascade_eval_stencil_comp.h"
#include "gpu_helpers.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "test_host.h"

using namespace canopy;
using reference::Transform34;
using test::compareAllLayers;
using test::compareLayer;
using test::CompareStats;
using test::cpuDraw;
using test::directionalFrame;
using test::kComputeSampledConsumer;
using test::kTransferConsumer;
using test::makeFoliageMesh;
using test::readLayers;
using test::segmentDistance;

// The tests that need a context on the test host (skipped without a device).
class ForestLight : public test::ContextTest {};

namespace {

// These tests read the map in the full-precision encoding unless they name another.
test::LightPassPtr makePass(Context* context, uint32_t size, uint32_t cascades, uint32_t maxInstances,
                            LightMapEncoding encoding = LightMapEncoding::Rgba32f, LightMapFit fit = InstancedLightPassDesc{}.fit) {
    return test::makeInstancedPass(context, size, cascades, maxInstances, encoding, fit);
}

CascadeCamera cameraAt(glm::dvec3 position, glm::dvec3 forward, float shadowDistance, float tanHalfFovY = 0.6f) {
    CascadeCamera c;
    forward = glm::normalize(forward);
    for (int k = 0; k < 3; ++k) c.position[k] = float(position[k]), c.forward[k] = float(forward[k]);
    c.tanHalfFovY = tanHalfFovY;
    c.aspect = 1.5f;
    c.nearDistance = 0.2f;
    c.shadowDistance = shadowDistance;
    return c;
}

using test::renderFrame;

glm::dmat4 matrixOf(const float m[16]) {
    glm::dmat4 out;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) out[c][r] = double(m[4 * c + r]);
    return out;
}

// A small grid of crowns with random yaw, non-uniform scale and height.
std::vector<Transform34> grove(uint32_t side, double spacing, glm::dvec3 origin, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> yaw(0.0, 6.283), scale(0.7, 1.3), jitter(-0.3, 0.3);
    std::vector<Transform34> out;
    for (uint32_t i = 0; i < side; ++i)
        for (uint32_t j = 0; j < side; ++j)
            out.push_back(reference::trsTransform(yaw(rng), glm::dvec3(scale(rng), scale(rng), scale(rng)),
                                                  origin + glm::dvec3(i * spacing + jitter(rng), 2.0 + jitter(rng), j * spacing + jitter(rng))));
    return out;
}

// What ctest/glsl/cascade_eval.glsl evaluates (Push::count.y).
enum class CascadeEval : uint32_t { Transmittance = 0, Stepped = 1, FirstSample = 2, NextSample = 3 };

// The evaluation kernels of one test, each made at its first use: lavapipe compiles a kernel at its
// first dispatch, seconds each on this machine without a shader cache.
struct CascadeKernels {
    std::unique_ptr<test::ComputeKernel> kernels[2];  // RGBA encodings, stencil encodings
    test::ComputeKernel& get(bool stencil) {
        std::unique_ptr<test::ComputeKernel>& k = kernels[stencil ? 1 : 0];
        if (!k)
            k = std::make_unique<test::ComputeKernel>(*test::testHost(), stencil ? cascade_eval_stencil_comp : cascade_eval_comp,
                                                      stencil ? sizeof cascade_eval_stencil_comp : sizeof cascade_eval_comp, 3,
                                                      true, 32, stencil ? 2 : 1);
        return *k;
    }
};

// canopy_cascades.glsl at `points` (xyz world, w alpha) against the pass's last frame (recorded for
// a compute consumer), in the encoding's form (the stencil encodings bind the count array too).
std::vector<glm::vec4> evaluateCascades(CascadeKernels& kernels, const LightCascadesInfo& info, const std::vector<glm::vec4>& points,
                                        CascadeEval what, glm::vec3 normal = glm::vec3(0.f, 1.f, 0.f)) {
    host::VulkanHost* h = test::testHost();
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    host::HostBuffer pointBuffer = h->createBuffer(points.size() * 16, storage, true);
    host::HostBuffer block = h->createBuffer(sizeof info.shading, storage, true);
    host::HostBuffer results = h->createBuffer(points.size() * 16, storage, true);
    std::memcpy(pointBuffer.mapped, points.data(), points.size() * 16);
    std::memcpy(block.mapped, &info.shading, sizeof info.shading);
    const bool stencil = info.countImage != VK_NULL_HANDLE;
    {
        test::ComputeKernel& kernel = kernels.get(stencil);
        const VkDescriptorImageInfo images[2] = {{info.sampler, info.arrayView, info.layout},
                                                 {info.sampler, info.countArrayView, info.layout}};
        kernel.bind({pointBuffer.buffer, block.buffer, results.buffer}, images);
        struct Push {
            glm::uvec4 count;
            glm::vec4 normal;
        } const push{glm::uvec4(uint32_t(points.size()), uint32_t(what), 0, 0), glm::vec4(normal, 0.f)};
        EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { kernel.record(cmd, &push, sizeof push, uint32_t(points.size())); }),
                  VK_SUCCESS);
    }
    std::vector<glm::vec4> out(points.size());
    std::memcpy(out.data(), results.mapped, points.size() * 16);
    for (host::HostBuffer* b : {&pointBuffer, &block, &results}) h->destroy(*b);
    return out;
}

}  // namespace

TEST_F(ForestLight, CascadesMatchRayReference) {
    const test::LeafMesh leaves = test::crownLeaves(40, 3, 1.f, 0.08f, 0.2f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(5, 2.5, glm::dvec3(0.0), 11);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 64);
    ASSERT_TRUE(pass);
    const CascadeCamera camera = cameraAt({-2.0, 1.8, -2.0}, {1.0, -0.1, 1.0}, 20.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    for (glm::vec3 d : {glm::vec3(0.3f, -1.f, 0.2f), glm::vec3(-0.5f, -0.6f, 0.4f)}) {
        SCOPED_TRACE(testing::Message() << "direction " << d.x << "," << d.y << "," << d.z);
        const auto layers = renderFrame(pass.get(), directionalFrame(d, &camera, &draw, 1));
        compareAllLayers(leaves, transforms, pass.get(), layers, 20);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        for (uint32_t c = 0; c < 3; ++c)
            for (int i = 0; i < 16; ++i)
                EXPECT_EQ(info.cascades[c].worldToLight[i], float(info.cascades[c].worldToLightPrecise[i])) << "the float matrix is the double one rounded";
        // Nested, growing cascades; the last holds every instance of the grove.
        for (uint32_t c = 1; c < 3; ++c) {
            EXPECT_GT(info.cascades[c].texelSize, info.cascades[c - 1].texelSize);
            EXPECT_GE(info.cascades[c].instancesDrawn, info.cascades[c - 1].instancesDrawn);
            EXPECT_GT(info.cascades[c].splitDistance, info.cascades[c - 1].splitDistance);
        }
        EXPECT_EQ(info.cascades[2].splitDistance, 20.f);
        EXPECT_LT(info.cascades[0].instancesDrawn, 25u) << "the nearest cascade should not reach every crown";
    }
}

// B is A translated by whole texels across the light: B's texels are A's, shifted by that many texels
// (counts exactly, depths to float rounding), and A's own texels do not change.
TEST_F(ForestLight, SecondInstanceIsTheFirstMovedByWholeTexels) {
    const test::LeafMesh leaves = test::crownLeaves(30, 5, 0.5f, 0.05f, 0.12f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 1, 4);
    ASSERT_TRUE(mesh && pass);
    // Light straight down: light x = world x, light y = world z (the basis of canopy.h's fit).
    const glm::vec3 down(0.f, -1.f, 0.f);
    const CascadeCamera camera = cameraAt({0.0, 2.0, 0.0}, {0.0, 0.0, 1.0}, 3.f, 0.3f);
    std::vector<Transform34> one = {reference::trsTransform(0.4, glm::dvec3(1.0), {-1.1, 2.0, 1.2})};
    FoliageDraw draw = cpuDraw(mesh.get(), one);
    const auto alone = renderFrame(pass.get(), directionalFrame(down, &camera, &draw, 1));
    const LightCascadesInfo first = lightCascadesInfo(pass.get());
    const double texel = first.cascades[0].texelSize;
    const int shiftX = 18, shiftY = 7;
    std::vector<Transform34> two = one;
    two.push_back(one[0]);
    two[1][3] = float(double(one[0][3]) + shiftX * texel);
    two[1][11] = float(double(one[0][11]) + shiftY * texel);
    ASSERT_EQ(double(two[1][3]) - double(one[0][3]), shiftX * texel) << "the move must be exact in float";
    draw = cpuDraw(mesh.get(), two);
    const auto both = renderFrame(pass.get(), directionalFrame(down, &camera, &draw, 1));
    const LightCascadesInfo second = lightCascadesInfo(pass.get());
    ASSERT_EQ(std::memcmp(first.cascades[0].worldToLight, second.cascades[0].worldToLight, 64), 0)
        << "same camera, same heights: the same window";
    // Texel centres within the snap of one of A's edges may go either way in the moved copy.
    const reference::InstancedScene scene(leaves.positions, leaves.indices, leaves.leafIds, one);
    const glm::dmat4 m = matrixOf(first.cascades[0].worldToLight);
    const uint32_t W = first.extent.width, H = first.extent.height;
    const double snap = std::ldexp(1.0, -int(test::testHost()->properties().limits.subPixelPrecisionBits)) + 1e-4;
    std::vector<bool> nearEdge(size_t(W) * H, false);
    for (size_t t = 0; t < scene.trianglesPerInstance(); ++t) {
        const std::array<glm::dvec2, 3> p = test::texelCorners(scene.triangle(0, t), m, W, H);
        for (uint32_t y = 0; y < H; ++y)
            for (uint32_t x = 0; x < W; ++x)
                for (int e = 0; e < 3; ++e)
                    if (segmentDistance({x + 0.5, y + 0.5}, p[e], p[(e + 1) % 3]) < snap) nearEdge[size_t(y) * W + x] = true;
    }
    uint32_t movedTexels = 0, excluded = 0;
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            const float* a = &alone[0][4 * (size_t(y) * W + x)];
            if (test::isEmptyTexel(a)) continue;
            const uint32_t bx = x + shiftX, by = y + shiftY;
            ASSERT_LT(bx, W);
            ASSERT_LT(by, H);
            const float* b = &both[0][4 * (size_t(by) * W + bx)];
            const float* aInBoth = &both[0][4 * (size_t(y) * W + x)];
            if (nearEdge[size_t(y) * W + x]) {
                ++excluded;
                continue;
            }
            ++movedTexels;
            // Counts exactly; depths to float rounding (the rasteriser interpolates the plane from
            // vertex positions that differ by whole texels, which rounds differently in the last bits).
            EXPECT_EQ(b[3], a[3]) << "count of texel " << x << "," << y << " moved to " << bx << "," << by;
            for (int k : {0, 1})
                EXPECT_NEAR(b[k], a[k], 1e-6) << "channel " << k << " of texel " << x << "," << y << " moved to " << bx << "," << by;
            for (int k : {0, 1, 3}) EXPECT_EQ(aInBoth[k], a[k]) << "A's own texel " << x << "," << y << " changed when B was added";
        }
    std::printf("%u texels of A found moved by (%d, %d) in B, %u near an edge excluded\n", movedTexels, shiftX, shiftY, excluded);
    EXPECT_GT(movedTexels, 40u);
    EXPECT_LT(excluded, movedTexels / 5);
}

// The host owns positions (RGBA32F, stride 16), opacity (R8_UNORM), 16-bit indices and the instance
// transforms (stride 64), writes them each frame with a copy, and records the barriers canopy.h
// states; synchronization validation (test_forest_light.sync) checks them. The second frame deforms
// the mesh (a sway): the map follows with nothing re-created.
TEST_F(ForestLight, HostBufferGeometryAndTransforms) {
    host::VulkanHost* h = test::testHost();
    test::LeafMesh leaves = test::crownLeaves(24, 9, 0.8f, 0.08f, 0.2f, true);
    const uint32_t vertexCount = uint32_t(leaves.leafIds.size());
    // The reference uses the opacity the R8_UNORM stream holds.
    std::vector<uint8_t> opacity(vertexCount);
    for (uint32_t v = 0; v < vertexCount; ++v) {
        opacity[v] = uint8_t(std::lround(255.0 * (1.0 - leaves.transparency[leaves.leafIds[v] - 1])));
    }
    for (uint32_t l = 0; l < leaves.leafCount; ++l)
        leaves.transparency[l] = 1.f - float(std::lround(255.0 * (1.0 - leaves.transparency[l]))) / 255.f;
    std::vector<uint16_t> indices(leaves.indices.begin(), leaves.indices.end());
    const std::vector<Transform34> transforms = {reference::trsTransform(0.3, glm::dvec3(1.0), {0.5, 2.0, 3.0}),
                                                 reference::trsTransform(-1.2, glm::dvec3(1.2, 0.9, 1.1), {-1.0, 2.3, 4.5})};

    const VkBufferUsageFlags dst = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    host::HostBuffer positions = h->createBuffer(VkDeviceSize(vertexCount) * 16, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    host::HostBuffer opacities = h->createBuffer(vertexCount, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    host::HostBuffer indexBuffer = h->createBuffer(indices.size() * 2, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | dst, false);
    host::HostBuffer instances = h->createBuffer(64 * transforms.size(), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, false);
    const VkDeviceSize stagingBytes = VkDeviceSize(vertexCount) * 16 + vertexCount + indices.size() * 2 + 64 * transforms.size();
    host::HostBuffer staging = h->createBuffer(stagingBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);

    FoliageMeshDesc desc;
    desc.source = GeometrySource::HostBuffers;
    desc.buffers.position = {positions.buffer, 0, 16, VK_FORMAT_R32G32B32A32_SFLOAT};
    desc.buffers.opacity = {opacities.buffer, 0, 1, VK_FORMAT_R8_UNORM};
    desc.buffers.indexBuffer = indexBuffer.buffer;
    desc.buffers.indexType = VK_INDEX_TYPE_UINT16;
    desc.buffers.indexCount = uint32_t(indices.size());
    // Bounds enclosing every pose drawn (the sway moves x by at most 0.2).
    for (int k = 0; k < 3; ++k) desc.buffers.boundsMin[k] = -1.2f, desc.buffers.boundsMax[k] = 1.2f;
    MemoryReport meshMemory;
    ASSERT_EQ(queryFoliageMeshMemory(context.get(), desc, &meshMemory), Result::Success);
    for (uint32_t i = 0; i < meshMemory.count; ++i) {
        EXPECT_STRNE(meshMemory.entries[i].name, "foliage_mesh.vertices") << "host geometry is never copied";
        EXPECT_STRNE(meshMemory.entries[i].name, "foliage_mesh.indices");
    }
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), desc);
    ASSERT_TRUE(mesh);
    EXPECT_EQ(foliageMeshIndexCount(mesh.get()), indices.size());
    test::LightPassPtr pass = makePass(context.get(), 64, 1, 0);
    ASSERT_TRUE(pass);

    FoliageDraw draw = test::bufferDraw(mesh.get(), uint32_t(transforms.size()), instances.buffer, 64);
    // World bounds enclosing both instances (their transformed mesh boxes).
    for (const Transform34& t : transforms)
        for (int corner = 0; corner < 8; ++corner) {
            const glm::dvec3 p = reference::transformPoint(
                t, glm::dvec3(corner & 1 ? 1.2 : -1.2, corner & 2 ? 1.2 : -1.2, corner & 4 ? 1.2 : -1.2));
            test::includeInWorldBounds(&draw, glm::vec3(p), 1e-3f);
        }
    const glm::vec3 light(0.2f, -1.f, 0.3f);
    for (int frameIndex = 0; frameIndex < 2; ++frameIndex) {
        SCOPED_TRACE(testing::Message() << "frame " << frameIndex);
        test::LeafMesh posed = leaves;
        for (size_t i = 0; i < posed.positions.size(); i += 3) posed.positions[i] += frameIndex * 0.15f * posed.positions[i + 1];
        auto* bytes = static_cast<uint8_t*>(staging.mapped);
        for (uint32_t v = 0; v < vertexCount; ++v) {
            const float p[4] = {posed.positions[3 * v], posed.positions[3 * v + 1], posed.positions[3 * v + 2], 1.f};
            std::memcpy(bytes + 16 * v, p, 16);
        }
        std::memcpy(bytes + 16 * vertexCount, opacity.data(), vertexCount);
        std::memcpy(bytes + 17 * vertexCount, indices.data(), indices.size() * 2);
        for (size_t i = 0; i < transforms.size(); ++i) std::memcpy(bytes + 17 * vertexCount + indices.size() * 2 + 64 * i, transforms[i].data(), 48);
        Result r = Result::VulkanError;
        ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) {
            // The previous frame's light pass read these buffers: write-after-read, an execution dependency.
            host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT,
                                VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
            // The copies, then canopy.h's barrier: the host's writes -> Canopy's vertex and index reads.
            test::copyToHostBuffers(cmd, staging.buffer,
                                    {{positions.buffer, VkDeviceSize(16) * vertexCount},
                                     {opacities.buffer, VkDeviceSize(vertexCount)},
                                     {indexBuffer.buffer, VkDeviceSize(indices.size() * 2)},
                                     {instances.buffer, VkDeviceSize(64 * transforms.size())}});
            r = recordLightPassFrame(pass.get(), cmd, directionalFrame(light, nullptr, &draw, 1));
        }), VK_SUCCESS);
        ASSERT_EQ(r, Result::Success) << resultString(r);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        const std::vector<uint8_t> raw = h->readImage(info.image, VK_FORMAT_R32G32B32A32_SFLOAT, info.extent, info.layout, 0);
        std::vector<std::vector<float>> layers(1, std::vector<float>(raw.size() / 4));
        std::memcpy(layers[0].data(), raw.data(), raw.size());
        compareAllLayers(posed, transforms, pass.get(), layers, 100);
        EXPECT_EQ(info.cascades[0].instancesDrawn, 2u);
    }
    mesh.reset();
    pass.reset();
    for (host::HostBuffer* b : {&positions, &opacities, &indexBuffer, &instances, &staging}) h->destroy(*b);
}

// Geometry bytes belong to the mesh and do not grow with instances; the pass's per-instance bytes
// are its ring: 48 bytes x cascades x frames in flight per instance of capacity.
TEST_F(ForestLight, MemoryPerAssetAndPerInstance) {
    const test::LeafMesh leaves = test::crownLeaves(50, 1, 1.f, 0.05f, 0.1f, false);
    FoliageMeshDesc desc;
    desc.arrays = leaves.desc();
    MemoryReport mesh;
    ASSERT_EQ(queryFoliageMeshMemory(context.get(), desc, &mesh), Result::Success);
    VkDeviceSize vertices = 0, sum = 0;
    for (uint32_t i = 0; i < mesh.count; ++i) {
        sum += mesh.entries[i].bytes;
        if (std::strcmp(mesh.entries[i].name, "foliage_mesh.vertices") == 0) vertices = mesh.entries[i].bytes;
    }
    EXPECT_GE(vertices, VkDeviceSize(leaves.leafIds.size()) * 32);
    EXPECT_EQ(sum, mesh.totalBytes);
    EXPECT_EQ(mesh.bytesPerInstance, 0u);

    auto passMemory = [&](uint32_t maxInstances, const char* name, VkDeviceSize* perInstance) {
        InstancedLightPassDesc d;
        d.width = d.height = 128;
        d.cascadeCount = 3;
        d.framesInFlight = 2;
        d.maxInstances = maxInstances;
        MemoryReport r;
        EXPECT_EQ(queryInstancedLightPassMemory(context.get(), d, &r), Result::Success);
        *perInstance = r.bytesPerInstance;
        for (uint32_t i = 0; i < r.count; ++i)
            if (std::strcmp(r.entries[i].name, name) == 0) return r.entries[i].bytes;
        return VkDeviceSize(0);
    };
    VkDeviceSize per100 = 0, per10k = 0;
    const VkDeviceSize ring100 = passMemory(100, "light_pass.instance_ring", &per100);
    const VkDeviceSize ring10k = passMemory(10000, "light_pass.instance_ring", &per10k);
    EXPECT_EQ(per100, 3u * 2u * 48u);
    EXPECT_EQ(per10k, per100);
    EXPECT_GE(ring100, 100u * per100);
    EXPECT_GE(ring10k, 10000u * per10k);
    EXPECT_LE(ring10k - ring100, 9900u * per100 + 4096u) << "the ring grows by bytesPerInstance (alignment aside)";
    VkDeviceSize unused = 0;
    EXPECT_EQ(passMemory(100, "light_pass.light_map", &unused), passMemory(10000, "light_pass.light_map", &unused));
    EXPECT_GE(passMemory(100, "light_pass.light_map", &unused), VkDeviceSize(128) * 128 * 16 * 3);
}

// An instance whose box misses a cascade's window is not drawn there; the count of drawn instances
// per cascade equals the count of boxes overlapping the window of the published matrix.
TEST_F(ForestLight, CascadeCulling) {
    const test::LeafMesh leaves = test::crownLeaves(20, 2, 1.f, 0.1f, 0.2f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 16);
    ASSERT_TRUE(mesh && pass);
    std::vector<Transform34> transforms;
    for (double z : {2.0, 10.0, 45.0, -300.0}) transforms.push_back(reference::trsTransform(0.0, glm::dvec3(1.0), {0.0, 0.0, z}));
    transforms.push_back(reference::trsTransform(0.0, glm::dvec3(1.0), {500.0, 0.0, 10.0}));
    const CascadeCamera camera = cameraAt({0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 60.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const auto layers = renderFrame(pass.get(), directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1));
    const LightCascadesInfo info = lightCascadesInfo(pass.get());
    const reference::InstancedScene scene(leaves.positions, leaves.indices, leaves.leafIds, transforms);
    uint32_t drawnSomewhere[5] = {};
    for (uint32_t c = 0; c < 3; ++c) {
        const glm::dmat4 m = matrixOf(info.cascades[c].worldToLight);
        uint32_t expected = 0;
        for (size_t i = 0; i < transforms.size(); ++i) {
            glm::dvec2 lo(1e30), hi(-1e30);
            for (size_t t = 0; t < scene.trianglesPerInstance(); ++t)
                for (const glm::dvec3& p : {scene.triangle(i, t).a, scene.triangle(i, t).b, scene.triangle(i, t).c}) {
                    const glm::dvec2 q(m * glm::dvec4(p, 1.0));
                    lo = glm::min(lo, q);
                    hi = glm::max(hi, q);
                }
            // The mesh box is a little larger than its triangles' hull: count what surely overlaps
            // and what surely does not.
            const bool inside = hi.x > -0.95 && lo.x < 0.95 && hi.y > -0.95 && lo.y < 0.95;
            const bool outside = hi.x < -1.2 || lo.x > 1.2 || hi.y < -1.2 || lo.y > 1.2;
            ASSERT_TRUE(inside || outside) << "instance " << i << " straddles cascade " << c << "'s edge: move it";
            if (inside) ++expected, ++drawnSomewhere[i];
        }
        EXPECT_EQ(info.cascades[c].instancesDrawn, expected) << "cascade " << c;
        EXPECT_EQ(info.cascades[c].drawsRecorded, expected > 0 ? 1u : 0u) << "cascade " << c;
    }
    EXPECT_EQ(drawnSomewhere[0], 3u) << "the nearest crown is in every cascade";
    EXPECT_LT(drawnSomewhere[2], 3u) << "the crown at 45 m is not in the nearest cascade";
    EXPECT_EQ(drawnSomewhere[3], 0u) << "a crown behind the camera, beyond every sphere, is never drawn";
    EXPECT_EQ(drawnSomewhere[4], 0u) << "a crown 500 m to the side is never drawn";
    compareAllLayers(leaves, transforms, pass.get(), layers, 0);  // the last cascade's texels exceed the leaves
}

// canopy_cascades.glsl on the GPU: the chosen cascade is the first whose window (less the margin)
// holds the point, the blend weight follows the band, and leaves under crowns are shadowed.
TEST_F(ForestLight, ShadingPicksAndBlendsCascades) {
    host::VulkanHost* h = test::testHost();
    const test::LeafMesh leaves = test::crownLeaves(60, 4, 1.f, 0.1f, 0.25f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 64);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> transforms = grove(6, 3.0, glm::dvec3(-6.0, 0.0, 0.0), 5);
    const CascadeCamera camera = cameraAt({0.0, 1.0, -2.0}, {0.1, 0.0, 1.0}, 30.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    LightPassFrame frame = directionalFrame({0.2f, -1.f, 0.1f}, &camera, &draw, 1);
    frame.consumer = kComputeSampledConsumer;
    Result r = Result::VulkanError;
    ASSERT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }), VK_SUCCESS);
    ASSERT_EQ(r, Result::Success);
    const LightCascadesInfo info = lightCascadesInfo(pass.get());

    // Points along the view axis, out past the last cascade, and the ground below the grove.
    std::vector<glm::vec4> points;
    for (int i = 0; i < 200; ++i) points.push_back(glm::vec4(0.3f, 1.0f, -2.f + 0.5f * float(i), 0.3f));
    for (int i = 0; i < 64; ++i) points.push_back(glm::vec4(-6.f + 0.25f * float(i), -1.f, 6.f, 0.3f));
    CascadeKernels kernels;
    const std::vector<glm::vec4> out = evaluateCascades(kernels, info, points, CascadeEval::Transmittance);
    const float margin = info.shading.selection[2], band = info.shading.selection[1];
    int seen[4] = {};
    uint32_t shadowedGround = 0;
    for (size_t i = 0; i < points.size(); ++i) {
        int expected = -1;
        float expectedBlend = 0.f;
        for (uint32_t c = 0; c < info.cascadeCount && expected < 0; ++c) {
            const glm::dvec4 clip = matrixOf(info.cascades[c].worldToLight) * glm::dvec4(glm::dvec3(points[i]), 1.0);
            const double edge = std::max(std::abs(clip.x), std::abs(clip.y)), limit = 1.0 - margin;
            if (edge >= limit) continue;
            expected = int(c);
            if (c + 1 < info.cascadeCount) expectedBlend = float(std::clamp((edge - limit * (1.0 - band)) / (limit * band), 0.0, 1.0));
        }
        EXPECT_EQ(int(out[i].x), expected) << "point " << i;
        EXPECT_NEAR(out[i].y, expectedBlend, 1e-4) << "point " << i;
        EXPECT_TRUE(out[i].z >= 0.f && out[i].z <= 1.f && out[i].w >= 0.f && out[i].w <= 1.f) << "point " << i;
        if (expected < 0) {
            EXPECT_EQ(out[i].w, 1.f) << "outside every cascade: unshadowed";
        }
        ++seen[expected + 1];
        if (i >= 200 && out[i].w < 0.99f) ++shadowedGround;
    }
    for (int c = 0; c < 4; ++c) EXPECT_GT(seen[c], 0) << "no point chose cascade " << c - 1;
    EXPECT_GT(shadowedGround, 16u) << "the ground under the grove is shadowed";
}

TEST_F(ForestLight, RefusesBadFramesAndRecordsNothing) {
    const test::LeafMesh leaves = test::crownLeaves(10, 6, 1.f, 0.1f, 0.2f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 32, 2, 4);
    ASSERT_TRUE(mesh && pass);
    const CascadeCamera camera = cameraAt({0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 30.f);
    std::vector<Transform34> good(2, reference::trsTransform(0.0, glm::dvec3(1.0), {0.0, 0.0, 5.0}));
    host::VulkanHost* h = test::testHost();
    auto refused = [&](const LightPassFrame& frame, const char* needle) {
        test::clearCanopyMessages();
        Result r = Result::Success;
        EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }), VK_SUCCESS);
        EXPECT_EQ(r, Result::InvalidArgument) << needle;
        EXPECT_TRUE(test::canopyMessageContains(needle)) << "no message names '" << needle << "'";
        EXPECT_EQ(lightCascadesInfo(pass.get()).layout, VK_IMAGE_LAYOUT_UNDEFINED) << "a refused frame recorded something";
    };
    std::vector<Transform34> bad = good;
    bad[1][5] = std::nanf("");
    FoliageDraw draw = cpuDraw(mesh.get(), bad);
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "draws[0] instance 1: the transform has a non-finite entry");
    bad = good;
    bad[1][7] = 2e18f;
    draw = cpuDraw(mesh.get(), bad);
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "beyond 1e18");
    std::vector<Transform34> many(5, good[0]);
    draw = cpuDraw(mesh.get(), many);
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "maxInstances");
    draw = cpuDraw(mesh.get(), good);
    refused(directionalFrame({0.f, -1.f, 0.f}, nullptr, &draw, 1), "camera is null");
    refused(directionalFrame({0.f, 0.f, 0.f}, &camera, &draw, 1), "light direction");
    CascadeCamera badCamera = camera;
    badCamera.shadowDistance = 0.1f;
    refused(directionalFrame({0.f, -1.f, 0.f}, &badCamera, &draw, 1), "nearDistance < shadowDistance");
    draw.indexCount = 7;
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "indexCount");
    draw.indexCount = 0;
    draw.transformBuffer = reinterpret_cast<VkBuffer>(uintptr_t(1));  // never used: refused first
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "exactly one of transforms");
    draw.transformBuffer = VK_NULL_HANDLE;
    draw.mesh = nullptr;
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "draws[0].mesh");
    LightPassFrame typed = directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1);
    typed.light.type = static_cast<LightType>(3);
    refused(typed, "light.type");
    // The single-tree setters do not take a frame pass at all: test_light_pass.cpp, LightPassTypes.FrameAndSingleTreePassesDoNotMix.

    InstancedLightPassDesc desc;
    desc.cascadeCount = 5;
    LightPass* raw = nullptr;
    EXPECT_EQ(createInstancedLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    desc.cascadeCount = 2;
    desc.framesInFlight = 0;
    EXPECT_EQ(createInstancedLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    desc.framesInFlight = 2;
    desc.maxInstances = 0xFFFFFFFFu;
    EXPECT_EQ(createInstancedLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    EXPECT_EQ(raw, nullptr);
}

// Zero scale collapses an instance (it draws nothing), a negative scale mirrors it, a huge scale
// covers the windows: each map is finite and matches the reference.
TEST_F(ForestLight, ZeroNegativeAndHugeScales) {
    const test::LeafMesh leaves = test::crownLeaves(30, 8, 1.f, 0.1f, 0.2f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 2, 8);
    ASSERT_TRUE(mesh && pass);
    const CascadeCamera camera = cameraAt({0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}, 25.f);
    const Transform34 plain = reference::trsTransform(0.5, glm::dvec3(1.0), {1.0, 1.0, 6.0});
    const Transform34 zero = reference::trsTransform(0.0, glm::dvec3(0.0), {-1.5, 1.0, 4.0});
    const Transform34 flat = reference::trsTransform(0.2, glm::dvec3(1.0, 0.0, 1.0), {-2.0, 1.0, 9.0});
    const Transform34 mirrored = reference::trsTransform(0.7, glm::dvec3(-1.0, 1.0, 1.3), {2.5, 1.5, 3.0});
    // Far larger than the cascades, and below them: its leaves cross the windows or miss them; the
    // depth range it stretches still holds the small crowns to float precision.
    const Transform34 huge = reference::trsTransform(0.1, glm::dvec3(1e5), {0.0, -2e5, 10.0});
    const Transform34 hugest = reference::trsTransform(0.3, glm::dvec3(1e16), {0.0, -3e16, 0.0});
    const std::vector<Transform34> sets[] = {{plain, zero, flat, mirrored}, {plain, mirrored, huge}, {plain, hugest}};
    for (const std::vector<Transform34>& set : sets) {
        SCOPED_TRACE(testing::Message() << set.size() << " instances");
        const FoliageDraw draw = cpuDraw(mesh.get(), set);
        const auto layers = renderFrame(pass.get(), directionalFrame({0.3f, -1.f, 0.2f}, &camera, &draw, 1));
        for (const auto& layer : layers)
            for (float v : layer) ASSERT_TRUE(std::isfinite(v));
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        if (set.back() == hugest) {
            // A 1e16 m crown stretches the depth range so far that the small one's depths collapse to
            // one float (handled: finite, still drawn and counted); the reference ray, starting half a
            // depth range (1e16 m) away, cannot resolve it, so only the coverage is checked.
            uint32_t covered = 0;
            for (size_t i = 0; i < layers[0].size(); i += 4) covered += test::isEmptyTexel(&layers[0][i]) ? 0u : 1u;
            EXPECT_GT(covered, 20u);
        } else {
            compareAllLayers(leaves, set, pass.get(), layers, 0);
        }
        EXPECT_EQ(info.cascades[0].instancesDrawn, uint32_t(set.size())) << "every instance reaches the nearest window";
    }
}

// 10,000 instances 1e4 m from the origin: the CPU folds each instance with the cascade matrix in
// double, so the map still matches the reference texel by texel.
TEST_F(ForestLight, TenThousandInstancesFarFromTheOrigin) {
    const test::LeafMesh leaves = test::crownLeaves(12, 12, 0.9f, 0.12f, 0.25f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 10000);
    ASSERT_TRUE(mesh && pass);
    const glm::dvec3 centre(1e4, 0.0, 1e4);
    const std::vector<Transform34> transforms = grove(100, 3.0, centre - glm::dvec3(150.0, 0.0, 150.0), 21);
    ASSERT_EQ(transforms.size(), 10000u);
    const CascadeCamera camera = cameraAt(centre + glm::dvec3(0.4, 1.7, 0.2), {1.0, -0.05, 0.3}, 40.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const auto layers = renderFrame(pass.get(), directionalFrame({0.4f, -1.f, 0.3f}, &camera, &draw, 1));
    compareAllLayers(leaves, transforms, pass.get(), layers, 100);
    const LightCascadesInfo info = lightCascadesInfo(pass.get());
    EXPECT_LT(info.cascades[2].instancesDrawn, 2000u) << "culling keeps far crowns out";
}

TEST_F(ForestLight, CameraInsideACrown) {
    const test::LeafMesh leaves = test::crownLeaves(80, 14, 1.5f, 0.08f, 0.2f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 32);
    ASSERT_TRUE(mesh && pass);
    const std::vector<Transform34> transforms = grove(3, 3.5, glm::dvec3(-3.5, 0.0, -3.5), 2);
    // The camera sits at the centre of the middle crown.
    const CascadeCamera camera = cameraAt(reference::transformPoint(transforms[4], glm::dvec3(0.0)), {0.3, 0.2, 1.0}, 15.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const auto layers = renderFrame(pass.get(), directionalFrame({-0.2f, -1.f, 0.4f}, &camera, &draw, 1));
    compareAllLayers(leaves, transforms, pass.get(), layers, 20);
    EXPECT_GE(lightCascadesInfo(pass.get()).cascades[0].instancesDrawn, 1u);
}

// Every layer starts empty at every record: a frame without draws (or whose instances are all culled)
// leaves only empty texels, after a frame that filled them. Both initialisations.
TEST_F(ForestLight, EveryLayerStartsEmpty) {
    const test::LeafMesh leaves = test::crownLeaves(40, 15, 1.f, 0.1f, 0.25f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const CascadeCamera camera = cameraAt({0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}, 20.f);
    const std::vector<Transform34> near = {reference::trsTransform(0.0, glm::dvec3(1.0), {0.0, 1.0, 3.0})};
    const std::vector<Transform34> far = {reference::trsTransform(0.0, glm::dvec3(1.0), {900.0, 1.0, 3.0})};
    for (LightMapInit init : {LightMapInit::LoadOpClear, LightMapInit::Draw}) {
        SCOPED_TRACE(testing::Message() << "LightMapInit " << uint32_t(init));
        InstancedLightPassDesc desc;
        desc.width = desc.height = 32;
        desc.cascadeCount = 3;
        desc.maxInstances = 4;
        desc.init = init;
        LightPass* raw = nullptr;
        ASSERT_EQ(createInstancedLightPass(context.get(), desc, &raw), Result::Success);
        test::LightPassPtr pass(raw);
        EXPECT_EQ(lightPassFeatures(pass.get()).initByDraw, init == LightMapInit::Draw);
        const FoliageDraw full = cpuDraw(mesh.get(), near), culled = cpuDraw(mesh.get(), far);
        for (const auto& [draw, drawCount, expectEmpty] : {std::tuple{&full, 1u, false}, std::tuple{&full, 0u, true},
                                                           std::tuple{&full, 1u, false}, std::tuple{&culled, 1u, true}}) {
            const auto layers = renderFrame(pass.get(), directionalFrame({0.f, -1.f, 0.f}, &camera, draw, drawCount));
            for (uint32_t c = 0; c < 3; ++c) {
                uint32_t filled = 0;
                for (size_t i = 0; i < layers[c].size(); i += 4) filled += test::isEmptyTexel(&layers[c][i]) ? 0u : 1u;
                if (expectEmpty) {
                    EXPECT_EQ(filled, 0u) << "layer " << c;
                } else {
                    EXPECT_GT(filled, 0u) << "layer " << c;
                }
            }
        }
    }
}

// Host-buffer meshes are validated by their description (Canopy cannot read the buffers): every bad
// field is refused by name and nothing is created.
TEST_F(ForestLight, RefusesBadHostGeometry) {
    host::VulkanHost* h = test::testHost();
    host::HostBuffer buffer = h->createBuffer(4096, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, false);
    const FoliageMeshDesc good = test::hostBufferMeshDesc(buffer.buffer);
    ASSERT_TRUE(makeFoliageMesh(context.get(), good));
    auto refused = [&](const FoliageMeshDesc& desc, const char* needle) { test::expectMeshRefused(context.get(), desc, needle); };
    FoliageMeshDesc d = good;
    d.buffers.position.buffer = VK_NULL_HANDLE;
    refused(d, "buffers.position.buffer");
    d = good;
    d.buffers.position.format = VK_FORMAT_R8G8B8A8_UNORM;
    refused(d, "buffers.position.format");
    d = good;
    d.buffers.position.stride = 8;
    refused(d, "buffers.position stride");
    d = good;
    d.buffers.opacity = {buffer.buffer, 2, 4, VK_FORMAT_R32_SFLOAT};
    refused(d, "buffers.opacity stride");
    d = good;
    d.buffers.maskLayer = {buffer.buffer, 0, 4, VK_FORMAT_R32_UINT};
    refused(d, "without buffers.texcoord");
    d = good;
    d.buffers.indexCount = 5;
    refused(d, "indexCount");
    d = good;
    d.buffers.indexType = VK_INDEX_TYPE_UINT8_EXT;
    refused(d, "indexType");
    d = good;
    d.buffers.boundsMax[1] = std::nanf("");
    refused(d, "boundsMin/boundsMax");
    d = good;
    d.buffers.boundsMax[1] = -2.f;
    refused(d, "boundsMin/boundsMax");
    d = good;
    d.source = static_cast<GeometrySource>(9);
    refused(d, "GeometrySource");
    h->destroy(buffer);
}

namespace {

constexpr LightMapEncoding kEncodings[] = {LightMapEncoding::Rgba32f, LightMapEncoding::Rgba16f, LightMapEncoding::Rgba16Unorm,
                                           LightMapEncoding::Rg32fStencil, LightMapEncoding::Rg16UnormStencil};

bool stencilEncoding(LightMapEncoding e) {
    return e == LightMapEncoding::Rg32fStencil || e == LightMapEncoding::Rg16UnormStencil;
}

bool memoryEntry(const MemoryReport& report, const char* name, VkDeviceSize* bytes) {
    for (uint32_t i = 0; i < report.count; ++i)
        if (std::strcmp(report.entries[i].name, name) == 0) return (*bytes = report.entries[i].bytes), true;
    return false;
}

}  // namespace

// Every encoding (InstancedLightPassDesc::encoding) in every cascade layer against the ray reference:
// opaque leaves (whole counts, exact in every encoding), depths within the encoding's step. The
// stencil encodings count in a stencil image with one layer per cascade. Plus the info's encoding
// fields, the shading block's decode and the memory entries.
TEST_F(ForestLight, EveryEncodingInEveryLayerMatchesRayReference) {
    const test::LeafMesh leaves = test::crownLeaves(40, 3, 1.f, 0.08f, 0.2f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(4, 2.5, glm::dvec3(0.0), 11);
    const CascadeCamera camera = cameraAt({-2.0, 1.8, -2.0}, {1.0, -0.1, 1.0}, 16.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const VkFormat formats[] = {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_R16G16B16A16_UNORM,
                                VK_FORMAT_R32G32_SFLOAT, VK_FORMAT_R16G16_UNORM};
    for (LightMapEncoding encoding : kEncodings) {
        SCOPED_TRACE(testing::Message() << "encoding " << uint32_t(encoding));
        test::LightPassPtr pass = makePass(context.get(), 64, 3, 64, encoding);
        ASSERT_TRUE(pass);
        const auto layers = renderFrame(pass.get(), directionalFrame({0.3f, -1.f, 0.2f}, &camera, &draw, 1));
        compareAllLayers(leaves, transforms, pass.get(), layers, 20);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        const bool stencil = stencilEncoding(encoding);
        EXPECT_EQ(info.encoding, encoding);
        EXPECT_EQ(info.format, formats[uint32_t(encoding)]);
        EXPECT_EQ(info.countImage != VK_NULL_HANDLE, stencil);
        EXPECT_EQ(info.countArrayView != VK_NULL_HANDLE, stencil);
        EXPECT_EQ(info.countFormat != VK_FORMAT_UNDEFINED, stencil);
        EXPECT_EQ(info.countScale, encoding == LightMapEncoding::Rgba16Unorm ? 255.f : 1.f) << "opaque leaves";
        EXPECT_EQ(info.shading.decode[0], info.countScale);
        EXPECT_EQ(info.shading.decode[1], float(uint32_t(encoding)));

        InstancedLightPassDesc desc;
        desc.width = desc.height = 128;
        desc.cascadeCount = 3;
        desc.encoding = encoding;
        MemoryReport report;
        ASSERT_EQ(queryInstancedLightPassMemory(context.get(), desc, &report), Result::Success);
        VkDeviceSize mapBytes = 0, countBytes = 0;
        EXPECT_TRUE(memoryEntry(report, "light_pass.light_map", &mapBytes));
        const VkDeviceSize texelBytes = encoding == LightMapEncoding::Rgba32f ? 16 : encoding == LightMapEncoding::Rg16UnormStencil ? 4 : 8;
        EXPECT_GE(mapBytes, VkDeviceSize(128) * 128 * 3 * texelBytes);
        EXPECT_EQ(memoryEntry(report, "light_pass.count_stencil", &countBytes), stencil);
        if (stencil) {
            EXPECT_GE(countBytes, VkDeviceSize(128) * 128 * 3) << "one stencil layer per cascade";
        }
    }
}

// The stencil encodings count leaves unweighted: countScale is the mean opacity of what the frame
// draws (each mesh's own mean over its leaves, weighted by the indices it draws times its
// instances), refreshed every record; the stencil itself holds the exact unweighted count. A
// host-buffer mesh with an opacity stream is refused by them, naming why.
TEST_F(ForestLight, StencilCountScaleFollowsTheFrame) {
    const test::LeafMesh mixed = test::crownLeaves(30, 5, 1.f, 0.08f, 0.2f, true);
    const test::LeafMesh opaque = test::crownLeaves(20, 6, 1.f, 0.08f, 0.2f, false);
    test::FoliageMeshPtr meshA = makeFoliageMesh(context.get(), mixed), meshB = makeFoliageMesh(context.get(), opaque);
    test::LightPassPtr pass = makePass(context.get(), 48, 1, 16, LightMapEncoding::Rg32fStencil);
    ASSERT_TRUE(meshA && meshB && pass);
    double meanA = 0.0;
    for (float a : mixed.transparency) meanA += 1.0 - double(a);
    meanA /= double(mixed.transparency.size());
    const std::vector<Transform34> two = {reference::trsTransform(0.2, glm::dvec3(1.0), {0.0, 2.0, 0.0}),
                                          reference::trsTransform(1.1, glm::dvec3(1.0), {1.2, 2.4, 0.5})};
    const std::vector<Transform34> three = {reference::trsTransform(0.0, glm::dvec3(1.0), {-1.0, 2.0, 1.0}),
                                            reference::trsTransform(0.5, glm::dvec3(1.0), {0.5, 1.5, -1.2}),
                                            reference::trsTransform(2.0, glm::dvec3(1.0), {2.0, 2.2, 1.4})};
    const glm::vec3 light(0.2f, -1.f, 0.3f);
    FoliageDraw draws[2] = {cpuDraw(meshA.get(), two), cpuDraw(meshB.get(), three)};
    renderFrame(pass.get(), directionalFrame(light, nullptr, draws, 1));
    EXPECT_NEAR(lightCascadesInfo(pass.get()).countScale, meanA, 1e-6);
    const auto layers = renderFrame(pass.get(), directionalFrame(light, nullptr, draws, 2));
    const double wA = double(mixed.indices.size()) * 2.0, wB = double(opaque.indices.size()) * 3.0;
    const LightCascadesInfo info = lightCascadesInfo(pass.get());
    EXPECT_NEAR(info.countScale, (wA * meanA + wB) / (wA + wB), 1e-6) << "the second record's frame";
    EXPECT_EQ(info.shading.decode[0], info.countScale);
    // The stencil against the reference's unweighted count (every leaf weight 1): the five placed
    // crowns merged into one mesh drawn once, as the reference scene takes one mesh.
    test::LeafMesh merged;
    merged.leafCount = 0;
    auto append = [&](const test::LeafMesh& m, const std::vector<Transform34>& placements) {
        for (const Transform34& t : placements) {
            const uint32_t base = uint32_t(merged.leafIds.size());
            for (size_t v = 0; v < m.leafIds.size(); ++v)
                merged.vertex(reference::transformPoint(t, glm::dvec3(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2])),
                              merged.leafCount + m.leafIds[v]);
            for (uint32_t index : m.indices) merged.indices.push_back(base + index);
            merged.leafCount += m.leafCount;
        }
    };
    append(mixed, two);
    append(opaque, three);
    const reference::InstancedScene scene(merged.positions, merged.indices, merged.leafIds,
                                          {reference::trsTransform(0.0, glm::dvec3(1.0), glm::dvec3(0.0))});
    std::vector<float> counts(layers[0]);
    for (size_t t = 0; 4 * t < counts.size(); ++t) counts[4 * t + 3] = std::round(counts[4 * t + 3] / info.countScale);
    EXPECT_GT(compareLayer(scene, {}, info.cascades[0].worldToLightPrecise, info.extent, counts).nonEmpty, 100u);

    // A host-buffer mesh with an opacity stream: refused by the stencil pass (nothing recorded).
    host::VulkanHost* h = test::testHost();
    host::HostBuffer buffer = h->createBuffer(4096, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, false);
    FoliageMeshDesc desc;
    desc.source = GeometrySource::HostBuffers;
    desc.buffers.position = {buffer.buffer, 0, 12, VK_FORMAT_R32G32B32_SFLOAT};
    desc.buffers.opacity = {buffer.buffer, 0, 4, VK_FORMAT_R32_SFLOAT};
    desc.buffers.indexBuffer = buffer.buffer;
    desc.buffers.indexCount = 6;
    for (int k = 0; k < 3; ++k) desc.buffers.boundsMin[k] = -1.f, desc.buffers.boundsMax[k] = 1.f;
    test::FoliageMeshPtr hostMesh = makeFoliageMesh(context.get(), desc);
    ASSERT_TRUE(hostMesh);
    const std::vector<Transform34> one(1, two[0]);
    const FoliageDraw hostDraw = cpuDraw(hostMesh.get(), one);
    test::clearCanopyMessages();
    const VkImageLayout before = lightCascadesInfo(pass.get()).layout;
    Result r = Result::Success;
    const LightPassFrame frame = directionalFrame(light, nullptr, &hostDraw, 1);
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }), VK_SUCCESS);
    EXPECT_EQ(r, Result::InvalidArgument);
    EXPECT_TRUE(test::canopyMessageContains("stencil encoding")) << "the refusal names the stencil encoding";
    EXPECT_EQ(lightCascadesInfo(pass.get()).layout, before);
    hostMesh.reset();
    h->destroy(buffer);
}

// LightMapFit::Foliage for a frame without a camera: each CPU instance is fitted by its mesh's
// outline through its transform, so the window is tighter than the one over the instances' boxes
// (Bounds) yet holds every vertex inside its margin, and the map matches the reference. A
// host-transform draw (transforms Canopy cannot read) keeps its box: both fits give one matrix.
TEST_F(ForestLight, FoliageFitWithoutCamera) {
    host::VulkanHost* h = test::testHost();
    const test::LeafMesh leaves = test::crownLeaves(80, 12, 1.f, 0.05f, 0.12f, false);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    const uint32_t W = 64;
    test::LightPassPtr tight = makePass(context.get(), W, 1, 8, LightMapEncoding::Rgba32f, LightMapFit::Foliage);
    test::LightPassPtr loose = makePass(context.get(), W, 1, 8, LightMapEncoding::Rgba32f, LightMapFit::Bounds);
    ASSERT_TRUE(mesh && tight && loose);
    const std::vector<Transform34> transforms = {reference::trsTransform(0.4, glm::dvec3(1.0), {0.0, 2.0, 0.0}),
                                                 reference::trsTransform(-0.9, glm::dvec3(1.3, 0.8, 1.1), {2.5, 2.2, 0.7})};
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const glm::vec3 light(0.3f, -1.f, 0.2f);
    const auto layers = renderFrame(tight.get(), directionalFrame(light, nullptr, &draw, 1));
    renderFrame(loose.get(), directionalFrame(light, nullptr, &draw, 1));
    const LightCascadesInfo fitted = lightCascadesInfo(tight.get()), boxed = lightCascadesInfo(loose.get());
    std::printf("texel: foliage %.4g, bounds %.4g\n", double(fitted.cascades[0].texelSize), double(boxed.cascades[0].texelSize));
    EXPECT_LT(fitted.cascades[0].texelSize, 0.9f * boxed.cascades[0].texelSize) << "a ball crown's box corners project wider";
    const glm::dmat4 m = test::matrixOf(fitted.cascades[0].worldToLightPrecise);
    for (const Transform34& t : transforms)
        for (size_t v = 0; v < leaves.leafIds.size(); ++v) {
            const glm::dvec3 p = reference::transformPoint(t, glm::dvec3(leaves.positions[3 * v], leaves.positions[3 * v + 1],
                                                                         leaves.positions[3 * v + 2]));
            const glm::dvec4 clip = m * glm::dvec4(p, 1.0);
            // At least one texel of margin: |x|, |y| <= 1 - 2 / W.
            EXPECT_LE(std::max(std::abs(clip.x), std::abs(clip.y)), 1.0 - 2.0 / W + 1e-9) << "vertex " << v;
            EXPECT_TRUE(clip.z >= 0.0 && clip.z <= 1.0) << "vertex " << v << " depth " << clip.z;
        }
    compareAllLayers(leaves, transforms, tight.get(), layers, 40);

    // The same instances from a host transform buffer: the box, whatever the fit.
    host::HostBuffer instances = h->createBuffer(48 * transforms.size(), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    for (size_t i = 0; i < transforms.size(); ++i) std::memcpy(static_cast<char*>(instances.mapped) + 48 * i, transforms[i].data(), 48);
    FoliageDraw hostDraw;
    hostDraw.mesh = mesh.get();
    hostDraw.instanceCount = uint32_t(transforms.size());
    hostDraw.transformBuffer = instances.buffer;
    for (int k = 0; k < 3; ++k) hostDraw.worldBoundsMin[k] = -3.f, hostDraw.worldBoundsMax[k] = 5.f;
    renderFrame(tight.get(), directionalFrame(light, nullptr, &hostDraw, 1));
    renderFrame(loose.get(), directionalFrame(light, nullptr, &hostDraw, 1));
    EXPECT_EQ(std::memcmp(lightCascadesInfo(tight.get()).cascades[0].worldToLightPrecise,
                          lightCascadesInfo(loose.get()).cascades[0].worldToLightPrecise, 16 * sizeof(double)),
              0);
    tight.reset();
    loose.reset();
    h->destroy(instances);
}

namespace {

// CPU forms of canopy_lighting.glsl's formulas (docs/lighting.md), in double, for the sample the
// shader decoded: the cascade functions must be the single-map functions on the chosen layer (and
// the next one, mixed by the blend weight).
struct DecodedSample {
    double zNear, zFar, count, zx;
};
DecodedSample decodedOf(const glm::vec4& v) { return {v.x, v.y, v.z, v.w}; }
bool emptySample(const DecodedSample& s) { return s.zNear > s.zFar && !(s.count > 0.0); }
double logOverOpacity(double alpha) { return alpha >= 1.0 ? -1.0 : std::log(alpha) / (1.0 - alpha); }
double transmittanceK(double weight, double fraction, double k) {
    if (!(weight > 0.0) || !(fraction > 0.0)) return 1.0;
    const double e = weight * std::min(fraction, 1.0) * k;
    return e > -87.0 ? std::exp(e) : 0.0;
}
double depthFraction(double z, double zn, double zf) {
    if (!(zf > zn)) return 0.0;
    const double t = (z - zn) / (zf - zn);
    return t > 0.0 ? std::min(t, 1.0) : 0.0;
}
double receiverFraction(double z, double zn, double zf) { return z >= zf ? 1.0 : !(z > zn) ? 0.0 : depthFraction(z, zn, zf); }
double smoothWhole(double k) {
    const double w = std::floor(k), f = k - w;
    return w + f * f * (3.0 - 2.0 * f);
}
// canopySteppedLeafFront with every leaf of weight o, the leaf at depth z (tolerance tol).
double steppedLeafFront(const DecodedSample& s, double z, double tol, double o) {
    if (emptySample(s) || !(s.count > 0.0) || !(z > s.zNear + tol)) return 0.0;
    const double others = std::max(s.count - o, 0.0);
    if (!(s.zFar > s.zNear) || z >= s.zFar - tol) return others;
    const double between = std::max(others - 2.0 * o, 0.0) / o * ((z - s.zNear) / (s.zFar - s.zNear));
    return std::min(o * (1.0 + smoothWhole(between)), others);
}
double steppedReceiverFront(const DecodedSample& s, double o) {
    if (emptySample(s) || !(s.count > 0.0) || !(s.zx > s.zNear)) return 0.0;
    if (!(s.zFar > s.zNear) || s.zx >= s.zFar) return s.count;
    const double between = std::max(s.count - 2.0 * o, 0.0) / o * ((s.zx - s.zNear) / (s.zFar - s.zNear));
    return std::min(o * (1.0 + smoothWhole(between)), s.count);
}
// The GLSL's canopyLightMapDepthTolerance.
double depthStepOf(LightMapEncoding e) {
    if (e == LightMapEncoding::Rgba16Unorm || e == LightMapEncoding::Rg16UnormStencil) return 1.0 / 65535.0;
    return e == LightMapEncoding::Rgba16f ? 1.0 / 2048.0 : 0.0;
}

// The sample of layer `c` at `p` decoded on the CPU from the read-back layer (as canopy_cascades.glsl
// does: count x countScale in readEncodedLayer, one-layer texels restored within two steps). False
// when p lies within 1e-3 texel of a texel edge (float and double may pick different texels).
bool cpuSample(const LightCascadesInfo& info, const std::vector<float>& layer, uint32_t c, glm::dvec3 p, DecodedSample* out) {
    const glm::dvec4 clip = matrixOf(info.cascades[c].worldToLight) * glm::dvec4(p, 1.0);
    const double tx = (clip.x * 0.5 + 0.5) * info.extent.width, ty = (clip.y * 0.5 + 0.5) * info.extent.height;
    const double fx = tx - std::floor(tx), fy = ty - std::floor(ty);
    if (std::min({fx, 1.0 - fx, fy, 1.0 - fy}) < 1e-3) return false;
    const int x = int(std::floor(tx)), y = int(std::floor(ty));
    if (x < 0 || y < 0 || x >= int(info.extent.width) || y >= int(info.extent.height)) return false;
    const float* t = &layer[4 * (size_t(y) * info.extent.width + size_t(x))];
    *out = {t[0], 1.0 - double(t[1]), t[3], clip.z};
    const double step = depthStepOf(info.encoding);
    if (out->zFar >= out->zNear && out->zFar - out->zNear <= 2.0 * step) out->zFar = out->zNear;
    return true;
}

bool nearDepth(double z, double edge) { return std::abs(z - edge) < 2e-5; }

// canopyLeafDepthAtTexelCentreOfSize: the plane through p with normal n at the centre of layer c's
// texel, and its tolerance (plus the encoding's step).
glm::dvec2 leafDepthAtTexelCentre(const LightCascadesInfo& info, uint32_t c, glm::dvec3 p, glm::dvec3 n) {
    const glm::dmat4 m = matrixOf(info.cascades[c].worldToLight);
    const glm::dvec4 clip = m * glm::dvec4(p, 1.0);
    const glm::dvec2 size(info.extent.width, info.extent.height);
    const glm::dvec2 texelPos = (glm::dvec2(clip) * 0.5 + 0.5) * size;
    const glm::dvec2 toCentre = glm::floor(texelPos) + 0.5 - texelPos;
    glm::dvec3 nc;
    for (int r = 0; r < 3; ++r) {
        const glm::dvec3 row(m[0][r], m[1][r], m[2][r]);
        nc[r] = glm::dot(row, n) / glm::dot(row, row);
    }
    const double nz = std::abs(nc.z) > 1e-20 ? nc.z : 1e-20;
    const glm::dvec2 slope = glm::clamp(-(glm::dvec2(nc) / nz) * (2.0 / size), glm::dvec2(-0.5), glm::dvec2(0.5));
    return {clip.z + glm::dot(slope, toCentre),
            2e-6 + (std::abs(slope.x) + std::abs(slope.y)) / 128.0 + depthStepOf(info.encoding)};
}

}  // namespace

// canopy_cascades.glsl in every encoding (the *Stencil forms for the stencil ones): the sample it
// decodes for the chosen cascade and the next equals the layer read back and decoded on the CPU, and
// the transmittance variant and the stepped model through the cascades equal their single-map
// formulas (CPU forms above) on those samples, mixed by the blend weight.
TEST_F(ForestLight, ShadingDecodesEveryEncodingAndBothModels) {
    const test::LeafMesh leaves = test::crownLeaves(60, 4, 1.f, 0.1f, 0.25f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(5, 3.0, glm::dvec3(-6.0, 0.0, 0.0), 5);
    const CascadeCamera camera = cameraAt({0.0, 1.0, -2.0}, {0.1, 0.0, 1.0}, 24.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const glm::vec3 light = glm::normalize(glm::vec3(0.2f, -1.f, 0.1f));
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> ux(-7.f, 9.f), uy(0.5f, 3.5f), uz(-1.f, 13.f);
    std::vector<glm::vec4> points;
    for (int i = 0; i < 400; ++i) points.push_back(glm::vec4(ux(rng), uy(rng), uz(rng), 0.3f));
    for (int i = 0; i < 64; ++i) points.push_back(glm::vec4(-6.f + 0.25f * float(i), -1.f, 6.f, 0.3f));
    const double alpha = 0.3, o = 1.0 - alpha, k = logOverOpacity(alpha);
    // A leaf tilted against the light: its plane is extrapolated to each layer's texel centre.
    const glm::vec3 leafNormal = glm::normalize(-light + glm::vec3(0.4f, 0.f, 0.3f));
    CascadeKernels kernels;
    for (LightMapEncoding encoding : kEncodings) {
        SCOPED_TRACE(testing::Message() << "encoding " << uint32_t(encoding));
        test::LightPassPtr pass = makePass(context.get(), 64, 3, 64, encoding);
        ASSERT_TRUE(pass);
        LightPassFrame frame = directionalFrame(light, &camera, &draw, 1);
        frame.consumer = kComputeSampledConsumer;
        Result r = Result::VulkanError;
        ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }),
                  VK_SUCCESS);
        ASSERT_EQ(r, Result::Success);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        const auto layers = readLayers(pass.get());
        const auto plain = evaluateCascades(kernels, info, points, CascadeEval::Transmittance);
        const auto stepped = evaluateCascades(kernels, info, points, CascadeEval::Stepped, leafNormal);
        const auto firsts = evaluateCascades(kernels, info, points, CascadeEval::FirstSample);
        const auto nexts = evaluateCascades(kernels, info, points, CascadeEval::NextSample);
        uint32_t compared = 0, shadowed = 0;
        for (size_t i = 0; i < points.size(); ++i) {
            const int c = int(plain[i].x);
            const float blend = plain[i].y;
            EXPECT_EQ(int(stepped[i].x), c);
            if (c < 0) continue;
            const DecodedSample first = decodedOf(firsts[i]), next = decodedOf(nexts[i]);
            DecodedSample cpuFirst, cpuNext;
            const bool nextLayer = blend > 0.f;
            if (!cpuSample(info, layers[c], uint32_t(c), glm::dvec3(points[i]), &cpuFirst) ||
                (nextLayer && !cpuSample(info, layers[c + 1], uint32_t(c + 1), glm::dvec3(points[i]), &cpuNext)))
                continue;
            if (!nextLayer) cpuNext = cpuFirst;
            for (auto [gpu, cpu] : {std::pair{first, cpuFirst}, std::pair{next, cpuNext}}) {
                EXPECT_NEAR(gpu.zNear, cpu.zNear, 1e-6) << "point " << i;
                EXPECT_NEAR(gpu.zFar, cpu.zFar, 1e-6) << "point " << i;
                EXPECT_NEAR(gpu.count, cpu.count, 1e-5 * (1.0 + cpu.count)) << "point " << i;
                EXPECT_NEAR(gpu.zx, cpu.zx, 1e-5) << "point " << i;
            }
            const glm::dvec2 leafDepth[2] = {leafDepthAtTexelCentre(info, uint32_t(c), glm::dvec3(points[i]), glm::dvec3(leafNormal)),
                                             leafDepthAtTexelCentre(info, uint32_t(nextLayer ? c + 1 : c), glm::dvec3(points[i]),
                                                                    glm::dvec3(leafNormal))};
            bool discontinuity = false;
            for (int j = 0; j < 2; ++j) {
                const DecodedSample& s = j == 0 ? first : next;
                const double z = leafDepth[j].x, t = leafDepth[j].y;
                discontinuity = discontinuity || nearDepth(s.zx, s.zNear) || nearDepth(s.zx, s.zFar) || nearDepth(z, s.zNear + t) ||
                                nearDepth(z, s.zFar - t);
            }
            if (discontinuity) continue;
            ++compared;
            auto blended = [&](auto f) { return (1.0 - blend) * f(first, leafDepth[0]) + blend * f(next, leafDepth[1]); };
            const double leafT = blended([&](const DecodedSample& s, glm::dvec2) {
                return emptySample(s) ? 1.0 : transmittanceK(s.count, depthFraction(s.zx, s.zNear, s.zFar), k);
            });
            const double receiverV = blended([&](const DecodedSample& s, glm::dvec2) {
                return emptySample(s) ? 1.0 : transmittanceK(s.count, receiverFraction(s.zx, s.zNear, s.zFar), k);
            });
            const double steppedT = blended(
                [&](const DecodedSample& s, glm::dvec2 z) { return transmittanceK(steppedLeafFront(s, z.x, z.y, o), 1.0, k); });
            const double steppedV =
                blended([&](const DecodedSample& s, glm::dvec2) { return transmittanceK(steppedReceiverFront(s, o), 1.0, k); });
            EXPECT_NEAR(plain[i].z, leafT, 1e-4) << "transmittance, point " << i;
            EXPECT_NEAR(plain[i].w, receiverV, 1e-4) << "receiver, point " << i;
            EXPECT_NEAR(stepped[i].z, steppedT, 1e-4) << "stepped leaf, point " << i;
            EXPECT_NEAR(stepped[i].w, steppedV, 1e-4) << "stepped receiver, point " << i;
            if (steppedV < 0.9) ++shadowed;
        }
        std::printf("encoding %u: %u points compared, %u shadowed under the stepped model\n", uint32_t(encoding), compared, shadowed);
        EXPECT_GT(compared, 250u);
        EXPECT_GT(shadowed, 30u) << "points inside and under the crowns are shadowed";
    }
}
