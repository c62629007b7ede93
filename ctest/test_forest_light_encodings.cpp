// Instanced light passes in every encoding (InstancedLightPassDesc::encoding) against the independent
// CPU ray caster for instanced scenes (ctest/reference/instanced_scene.h): every cascade layer, the
// stencil count scale, and the foliage fit without a camera.
#include "forest_light_helpers.h"

using namespace canopy::forest_test;  // and canopy, through it

namespace {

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
