// The negative half of the host-buffer barrier test (test_host_geometry): the same frames, recorded
// WITHOUT the barrier canopy.h asks the host for (its copy -> Canopy's vertex and index reads), must
// be reported by synchronization validation, and WITH it must not. lavapipe executes in order, so a
// missing barrier renders correctly there: only the layer can tell. This test makes its own host with
// synchronization validation on, whatever the ctest variant, and counts the layer's SYNC-HAZARD
// messages itself (any other validation error still fails the test). Each case records a first
// frame with the barrier and measures the second: the first record of a mesh or a bake carries
// Canopy's own upload (alpha masks), whose closing barrier would also cover the host's copy.
#include <gtest/gtest.h>

#include <canopy/bake.h>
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

// Two submissions of the host's vertex write followed by `record`: the first with the barrier (the
// resources' first use), the second, the one whose validation counts are kept in s.counts, with the
// barrier only when `barrier`.
template <typename Record>
void submitAfterWrite(SyncHost& s, test::HostTreeBuffers& buffers, const test::HostTree& tree, bool barrier, Record record) {
    for (const bool measured : {false, true}) {
        s.counts = {};
        s.host->submitAndWait([&](VkCommandBuffer cmd) {
            buffers.recordWrite(cmd, tree.vertices, barrier || !measured);
            record(cmd);
        });
    }
}

// A host tree (60 leaves) in host buffers; `run(s, buffers, tree)` creates its Canopy objects and
// submits through submitAfterWrite. The validation counts of the measured submission ({-1, ...}
// without a device).
template <typename Run>
Counts hazardsOf(uint32_t seed, bool withOccluders, Run run) {
    SyncHost s;
    if (!s.host || !s.context) return {-1, -1, -1};
    const test::HostTree tree = test::makeHostTree(60, seed, withOccluders);
    test::HostTreeBuffers buffers(*s.host, tree);
    run(s, buffers, tree);
    return s.counts;
}

// One light-pass frame of host-buffer foliage after the host's write, with or without the barrier.
Counts lightPassFrame(bool barrier) {
    return hazardsOf(2, false, [&](SyncHost& s, test::HostTreeBuffers& buffers, const test::HostTree& tree) {
        FoliageMesh* mesh = nullptr;
        LightPass* pass = nullptr;
        EXPECT_EQ(createFoliageMesh(s.context, {.source = GeometrySource::HostBuffers, .buffers = buffers.lightPassDesc(1.f)}, &mesh),
                  Result::Success);
        EXPECT_EQ(createInstancedLightPass(s.context, {.width = 32, .height = 32, .cascadeCount = 1, .maxInstances = 1}, &pass),
                  Result::Success);
        const float identity[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
        const FoliageDraw draw{.mesh = mesh, .instanceCount = 1, .transforms = identity};
        const WindDesc wind{.strength = 1.f};
        LightPassFrame frame;
        frame.draws = &draw;
        frame.drawCount = 1;
        frame.wind = &wind;
        submitAfterWrite(s, buffers, tree, barrier, [&](VkCommandBuffer cmd) {
            EXPECT_EQ(recordLightPassFrame(pass, cmd, frame), Result::Success);
        });
        destroyLightPass(pass);
        destroyFoliageMesh(mesh);
    });
}

// One bake of host-buffer geometry after the host's write, with or without the barrier.
Counts bake(bool barrier) {
    return hazardsOf(4, true, [&](SyncHost& s, test::HostTreeBuffers& buffers, const test::HostTree& tree) {
        Bake* b = nullptr;
        EXPECT_EQ(createBake(s.context, {.source = GeometrySource::HostBuffers, .buffers = buffers.bakeDesc(), .resolution = 32}, &b),
                  Result::Success);
        submitAfterWrite(s, buffers, tree, barrier, [&](VkCommandBuffer cmd) { EXPECT_EQ(recordBake(b, cmd), Result::Success); });
        destroyBake(b);
    });
}

}  // namespace

namespace {
// With the barrier no hazard; without it synchronization validation must report Canopy's vertex
// reads racing the host's copy (read after write); no other validation error either way.
void expectHazardOnlyWithoutBarrier(const char* what, Counts (*measure)(bool barrier)) {
    const Counts with = measure(true), without = measure(false);
    if (with.hazards < 0) GTEST_SKIP() << "CANOPY_NO_DEVICE: no Vulkan device";
    std::printf("%s: %d hazard(s) with the barrier, %d without (%d read-after-write)\n", what, with.hazards, without.hazards,
                without.readAfterWrite);
    EXPECT_EQ(with.hazards, 0);
    EXPECT_GE(without.readAfterWrite, 1) << "synchronization validation must report Canopy's vertex reads racing the host's copy";
    EXPECT_EQ(with.otherErrors + without.otherErrors, 0);
}
}  // namespace

TEST(SyncHazard, LightPassReadsHostBuffersOnlyAfterTheBarrier) { expectHazardOnlyWithoutBarrier("light pass", &lightPassFrame); }

TEST(SyncHazard, BakeReadsHostBuffersOnlyAfterTheBarrier) { expectHazardOnlyWithoutBarrier("bake", &bake); }
