// The negative half of the host-buffer barrier test (test_host_geometry): the same frames, recorded
// WITHOUT the barrier canopy.h asks the host for (its copy -> Canopy's vertex and index reads), must
// be reported by synchronization validation, and WITH it must not. lavapipe executes in order, so a
// missing barrier renders correctly there: only the layer can tell. This test makes its own host with
// synchronization validation on, whatever the ctest variant, and counts the layer's SYNC-HAZARD
// messages itself (any other validation error still fails the test). Each case records a first
// frame with the barrier and measures the second: the first record of a mesh or a bake carries
// Canopy's own upload (alpha masks), whose closing barrier would also cover the host's copy.
#include <gtest/gtest.h>

#include <canopy/canopy.h>
#include <canopy/wind.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "host_geometry_fixture.h"
#include "test_host.h"

using namespace canopy;

namespace {

struct Counts {
    int hazards = 0, readAfterWrite = 0, otherErrors = 0;
};

struct SyncHost {
    Counts counts;
    std::unique_ptr<host::VulkanHost> host;
    Context* context = nullptr;

    SyncHost() {
        host::HostOptions options;
        options.validation = true;
        options.synchronizationValidation = true;
        options.onValidationMessage = [this](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
            if (!(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) || std::strstr(message, "loader_") == message) return;
            const bool hazard = std::strstr(id, "SYNC-HAZARD") != nullptr;
            counts.hazards += hazard;
            counts.readAfterWrite += std::strstr(id, "SYNC-HAZARD-READ-AFTER-WRITE") != nullptr;
            counts.otherErrors += !hazard;
            std::fprintf(stderr, "%s [%s] %.300s\n", hazard ? "hazard" : "VALIDATION ERROR", id, message);
        };
        std::string error;
        host = host::VulkanHost::create(options, &error);
        if (host && createContext(host->contextDesc(), &context) != Result::Success) context = nullptr;
    }
    ~SyncHost() {
        destroyContext(context);
    }
};

// One light-pass frame of host-buffer foliage after the host's write, with or without the barrier.
Counts lightPassFrame(bool barrier) {
    SyncHost s;
    if (!s.host || !s.context) return {-1, -1, -1};
    const test::HostTree tree = test::makeHostTree(60, 2, false);
    Counts result;
    {
        test::HostTreeBuffers buffers(*s.host, tree);
        FoliageMeshDesc desc;
        desc.source = GeometrySource::HostBuffers;
        desc.buffers = buffers.lightPassDesc(1.f);
        FoliageMesh* mesh = nullptr;
        LightPass* pass = nullptr;
        InstancedLightPassDesc passDesc;
        passDesc.width = passDesc.height = 32;
        passDesc.cascadeCount = 1;
        passDesc.maxInstances = 1;
        EXPECT_EQ(createFoliageMesh(s.context, desc, &mesh), Result::Success);
        EXPECT_EQ(createInstancedLightPass(s.context, passDesc, &pass), Result::Success);
        const float identity[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
        FoliageDraw draw;
        draw.mesh = mesh;
        draw.instanceCount = 1;
        draw.transforms = identity;
        WindDesc wind;
        wind.strength = 1.f;
        LightPassFrame frame;
        frame.draws = &draw;
        frame.drawCount = 1;
        frame.wind = &wind;
        for (const bool measured : {false, true}) {
            s.counts = {};
            s.host->submitAndWait([&](VkCommandBuffer cmd) {
                buffers.recordWrite(cmd, tree.vertices, barrier || !measured);
                EXPECT_EQ(recordLightPassFrame(pass, cmd, frame), Result::Success);
            });
        }
        destroyLightPass(pass);
        destroyFoliageMesh(mesh);
        result = s.counts;
    }
    return result;
}

// One bake of host-buffer geometry after the host's write, with or without the barrier.
Counts bake(bool barrier) {
    SyncHost s;
    if (!s.host || !s.context) return {-1, -1, -1};
    const test::HostTree tree = test::makeHostTree(60, 4, true);
    Counts result;
    {
        test::HostTreeBuffers buffers(*s.host, tree);
        BakeDesc desc;
        desc.source = GeometrySource::HostBuffers;
        desc.buffers = buffers.bakeDesc();
        desc.resolution = 32;
        Bake* b = nullptr;
        EXPECT_EQ(createBake(s.context, desc, &b), Result::Success);
        for (const bool measured : {false, true}) {
            s.counts = {};
            s.host->submitAndWait([&](VkCommandBuffer cmd) {
                buffers.recordWrite(cmd, tree.vertices, barrier || !measured);
                EXPECT_EQ(recordBake(b, cmd), Result::Success);
            });
        }
        destroyBake(b);
        result = s.counts;
    }
    return result;
}

}  // namespace

TEST(SyncHazard, LightPassReadsHostBuffersOnlyAfterTheBarrier) {
    const Counts with = lightPassFrame(true), without = lightPassFrame(false);
    if (with.hazards < 0) GTEST_SKIP() << "CANOPY_NO_DEVICE: no Vulkan device";
    std::printf("light pass: %d hazard(s) with the barrier, %d without (%d read-after-write)\n", with.hazards, without.hazards,
                without.readAfterWrite);
    EXPECT_EQ(with.hazards, 0);
    EXPECT_GE(without.readAfterWrite, 1) << "synchronization validation must report Canopy's vertex reads racing the host's copy";
    EXPECT_EQ(with.otherErrors + without.otherErrors, 0);
}

TEST(SyncHazard, BakeReadsHostBuffersOnlyAfterTheBarrier) {
    const Counts with = bake(true), without = bake(false);
    if (with.hazards < 0) GTEST_SKIP() << "CANOPY_NO_DEVICE: no Vulkan device";
    std::printf("bake: %d hazard(s) with the barrier, %d without (%d read-after-write)\n", with.hazards, without.hazards,
                without.readAfterWrite);
    EXPECT_EQ(with.hazards, 0);
    EXPECT_GE(without.readAfterWrite, 1);
    EXPECT_EQ(with.otherErrors + without.otherErrors, 0);
}
