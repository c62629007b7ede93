// What the forest light tests share (test_forest_light*.cpp): the ForestLight fixture, instanced
// passes in a chosen encoding, cascade cameras, random groves, and the compute kernels that evaluate
// glsl/canopy_cascades.glsl (ctest/glsl/cascade_eval*.comp, embedded into each test that includes this).
#pragma once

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

namespace canopy::forest_test {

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

// These tests read the map in the full-precision encoding unless they name another.
inline test::LightPassPtr makePass(Context* context, uint32_t size, uint32_t cascades, uint32_t maxInstances,
                                   LightMapEncoding encoding = LightMapEncoding::Rgba32f, LightMapFit fit = InstancedLightPassDesc{}.fit) {
    return test::makeInstancedPass(context, size, cascades, maxInstances, encoding, fit);
}

inline CascadeCamera cameraAt(glm::dvec3 position, glm::dvec3 forward, float shadowDistance, float tanHalfFovY = 0.6f) {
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

inline glm::dmat4 matrixOf(const float m[16]) {
    glm::dmat4 out;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) out[c][r] = double(m[4 * c + r]);
    return out;
}

// A small grid of crowns with random yaw, non-uniform scale and height.
inline std::vector<Transform34> grove(uint32_t side, double spacing, glm::dvec3 origin, uint32_t seed) {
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
inline std::vector<glm::vec4> evaluateCascades(CascadeKernels& kernels, const LightCascadesInfo& info, const std::vector<glm::vec4>& points,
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

// Every encoding of the light maps.
inline constexpr LightMapEncoding kEncodings[] = {LightMapEncoding::Rgba32f, LightMapEncoding::Rgba16f, LightMapEncoding::Rgba16Unorm,
                                                  LightMapEncoding::Rg32fStencil, LightMapEncoding::Rg16UnormStencil};

inline bool stencilEncoding(LightMapEncoding e) {
    return e == LightMapEncoding::Rg32fStencil || e == LightMapEncoding::Rg16UnormStencil;
}

}  // namespace canopy::forest_test
