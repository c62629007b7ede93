// Instanced foliage and cascaded light maps (createFoliageMesh, createInstancedLightPass,
// recordLightPassFrame) against the independent CPU ray caster for instanced scenes
// (ctest/reference/instanced_scene.h): for every texel centre of every cascade layer, a ray along
// the light built from the matrix lightCascadesInfo returns (inverted here in double) gives the
// nearest and farthest leaf depth and the opacity-weighted leaf count over every instance; the
// decoded layer must match, as the single-tree test does (texel centres within the rasteriser's
// vertex snap of an edge excluded). Plus: a second instance is the first moved by whole texels;
// host-buffer geometry and transforms with the host's barriers; memory per asset and per
// instance; per-cascade culling; the inner cascades' reach; the shading include's cascade choice; refusals; zero, negative
// and huge scales; 10,000 instances 1e4 m from the origin; a camera inside a crown.
// Encodings: test_forest_light_encodings.cpp; the shading include: test_forest_light_shading.cpp.
#include "forest_light_helpers.h"

using namespace canopy::forest_test;  // and canopy, through it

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

// CascadeCamera::innerCascadesReach: the layers before the last split [near, reach] among themselves
// (near 0.2, reach 5, lambda 0.75, 3 layers: 0.75 sqrt(0.2 x 5) + 0.25 (0.2 + 4.8 / 2) = 1.4, then 5)
// and the last reaches the shadow distance; the maps match the ray reference as above, and the inner
// layers' texels and instances stay when the shadow distance triples (a bigger scene's far plane),
// where without the reach they grow.
TEST_F(ForestLight, InnerCascadesReachKeepsTheInnerLayersWhereTheViewPutsThem) {
    const test::LeafMesh leaves = test::crownLeaves(40, 3, 1.f, 0.08f, 0.2f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(5, 2.5, glm::dvec3(0.0), 11);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 64);
    ASSERT_TRUE(pass);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const glm::vec3 direction(0.3f, -1.f, 0.2f);
    auto layersWith = [&](float shadowDistance, float reach, bool compare) {
        CascadeCamera camera = cameraAt({-2.0, 1.8, -2.0}, {1.0, -0.1, 1.0}, shadowDistance);
        camera.innerCascadesReach = reach;
        const auto layers = renderFrame(pass.get(), directionalFrame(direction, &camera, &draw, 1));
        if (compare) compareAllLayers(leaves, transforms, pass.get(), layers, 20);
        return lightCascadesInfo(pass.get());
    };
    const LightCascadesInfo near = layersWith(20.f, 5.f, true);
    EXPECT_NEAR(near.cascades[0].splitDistance, 1.4f, 1e-5f);
    EXPECT_NEAR(near.cascades[1].splitDistance, 5.f, 1e-5f);
    EXPECT_EQ(near.cascades[2].splitDistance, 20.f);
    const LightCascadesInfo far = layersWith(60.f, 5.f, false);
    for (uint32_t c = 0; c < 2; ++c) {
        EXPECT_EQ(far.cascades[c].splitDistance, near.cascades[c].splitDistance) << "layer " << c;
        EXPECT_EQ(far.cascades[c].texelSize, near.cascades[c].texelSize) << "layer " << c;
        EXPECT_EQ(far.cascades[c].instancesDrawn, near.cascades[c].instancesDrawn) << "layer " << c;
    }
    EXPECT_GT(far.cascades[2].texelSize, near.cascades[2].texelSize);
    // Without the reach (the default) the inner layers follow the shadow distance.
    const LightCascadesInfo defaultNear = layersWith(20.f, 0.f, false), defaultFar = layersWith(60.f, 0.f, false);
    EXPECT_GT(defaultFar.cascades[1].texelSize, 2.f * defaultNear.cascades[1].texelSize);
}

// CPU transforms read in place from a host's larger records (FoliageDraw::transformStride, here
// 96-byte records): the rows at offset 0 of each record, the rest never
// read (NaN there: a read would be refused as non-finite). Against the ray reference as above.
TEST_F(ForestLight, StridedCpuTransformsMatchRayReference) {
    const test::LeafMesh leaves = test::crownLeaves(40, 3, 1.f, 0.08f, 0.2f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(5, 2.5, glm::dvec3(0.0), 11);
    constexpr size_t kRecordFloats = 24;  // 96 bytes: the rows, then 12 floats that are not the transform's
    std::vector<float> records(kRecordFloats * transforms.size(), std::nanf(""));
    for (size_t i = 0; i < transforms.size(); ++i) std::copy(transforms[i].begin(), transforms[i].end(), records.begin() + kRecordFloats * i);
    test::LightPassPtr pass = makePass(context.get(), 64, 3, 64);
    ASSERT_TRUE(pass);
    const CascadeCamera camera = cameraAt({-2.0, 1.8, -2.0}, {1.0, -0.1, 1.0}, 20.f);
    FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    draw.transforms = records.data();
    draw.transformStride = uint32_t(kRecordFloats * sizeof(float));
    const auto layers = renderFrame(pass.get(), directionalFrame({0.3f, -1.f, 0.2f}, &camera, &draw, 1));
    compareAllLayers(leaves, transforms, pass.get(), layers, 20);
    EXPECT_EQ(lightCascadesInfo(pass.get()).cascades[2].instancesDrawn, uint32_t(transforms.size())) << "the last cascade holds the grove";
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
// states; synchronization validation (on in every run of the test) checks them. The second frame deforms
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
    badCamera = camera;
    for (float reach : {40.f, -1.f, std::nanf("")}) {
        badCamera.innerCascadesReach = reach;
        refused(directionalFrame({0.f, -1.f, 0.f}, &badCamera, &draw, 1), "CascadeCamera.innerCascadesReach must be 0 or in");
    }
    draw.indexCount = 7;
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "indexCount");
    draw.indexCount = 0;
    draw.transformBuffer = reinterpret_cast<VkBuffer>(uintptr_t(1));  // never used: refused first
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "exactly one of transforms");
    draw.transformBuffer = VK_NULL_HANDLE;
    draw.transformStride = 40;  // CPU records shorter than the 12 floats
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "draws[0].transformStride 40 must be >= 48");
    draw.transformStride = 50;
    refused(directionalFrame({0.f, -1.f, 0.f}, &camera, &draw, 1), "draws[0].transformStride 50 must be >= 48 and a multiple of 4");
    draw.transformStride = FoliageDraw{}.transformStride;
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
