// glsl/canopy_temporal.glsl, the temporal-V include a host's fragment shader calls, evaluated on the
// GPU (ctest/glsl/temporal_eval.comp) for analytic cases: a point in the middle of last frame's view
// lands in the middle pixel, one behind the camera or off screen has no history, a stored position
// that moved beyond the tolerance is rejected and the same point kept, and the blend's acne rule
// (V = 1 taken as it is). Then random cases against a CPU twin of the reprojection and the rule.
#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "gpu_helpers.h"
#include "temporal_eval_comp.h"
#include "test_host.h"

using namespace canopy;

namespace {

struct Case {
    glm::vec4 point;   // xyz, w = the history's size in pixels (square)
    glm::vec4 stored;  // the history's position (w 1 = a surface)
    glm::vec4 camera;  // xyz, w = tolerance per unit of camera distance
    glm::vec4 blend;   // current V, history V, weight of the current frame
};
struct Push {
    glm::mat4 prevViewProj;
    glm::uvec4 count;
};

constexpr float kSize = 64.f;
const glm::vec3 kEye(0.f, 0.f, 5.f);

// Last frame's camera: at kEye looking at the origin, 60 degrees, square.
glm::mat4 previousViewProj() {
    return glm::perspective(glm::radians(60.f), 1.f, 0.1f, 100.f) * glm::lookAt(kEye, glm::vec3(0.f), glm::vec3(0.f, 1.f, 0.f));
}

std::vector<glm::vec4> evaluate(const std::vector<Case>& cases) {
    host::VulkanHost* h = test::testHost();
    test::ComputeKernel kernel(*h, temporal_eval_comp, sizeof temporal_eval_comp, 2, false, sizeof(Push));
    host::HostBuffer in = h->createBuffer(cases.size() * sizeof(Case), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    host::HostBuffer out = h->createBuffer(cases.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memcpy(in.mapped, cases.data(), cases.size() * sizeof(Case));
    kernel.bind({in.buffer, out.buffer});
    const Push push{previousViewProj(), glm::uvec4(uint32_t(cases.size()), 0, 0, 0)};
    std::vector<glm::vec4> results(cases.size(), glm::vec4(NAN));
    if (h->submitAndWait([&](VkCommandBuffer cmd) { kernel.record(cmd, &push, sizeof push, uint32_t(cases.size())); }) == VK_SUCCESS)
        std::memcpy(results.data(), out.mapped, results.size() * sizeof(glm::vec4));
    h->destroy(in);
    h->destroy(out);
    return results;
}

Case samePointCase(glm::vec3 p) { return {glm::vec4(p, kSize), glm::vec4(p, 1.f), glm::vec4(kEye, 0.01f), glm::vec4(0.5f, -1.f, 0.25f, 0.f)}; }

}  // namespace

TEST(TemporalInclude, AnalyticReprojectionRejectAndBlend) {
    CANOPY_REQUIRE_DEVICE();
    std::vector<Case> cases;
    cases.push_back(samePointCase({0.f, 0.f, 0.f}));    // 0: the view's centre, the same point stored
    cases.push_back(samePointCase({0.f, 0.f, 10.f}));   // 1: behind last frame's camera
    cases.push_back(samePointCase({100.f, 0.f, 0.f}));  // 2: far off screen to the side
    Case moved = samePointCase({0.f, 0.f, 0.f});        // 3: another point in that texel: 0.2 away, tolerance 0.01 x 5 = 0.05
    moved.stored.x += 0.2f;
    cases.push_back(moved);
    Case near = moved;                                  // 4: 0.04 away, within the tolerance: kept
    near.stored.x = 0.04f;
    cases.push_back(near);
    Case empty = samePointCase({0.f, 0.f, 0.f});        // 5: nothing was drawn there (w 0)
    empty.stored.w = 0.f;
    cases.push_back(empty);
    // 6: the blend, 7: V = 1 is taken as it is (the acne rule), 8: no history.
    for (const glm::vec4 blend : {glm::vec4(0.5f, 0.2f, 0.25f, 0.f), glm::vec4(1.f, 0.2f, 0.25f, 0.f), glm::vec4(0.4f, -1.f, 0.25f, 0.f)}) {
        Case b = samePointCase({0.f, 0.f, 0.f});
        b.blend = blend;
        cases.push_back(b);
    }
    // 9: a point on the right edge of last frame's view (x = tan 30 deg x 5): pixel x = size, off screen.
    cases.push_back(samePointCase({5.f * std::tan(glm::radians(30.f)) * 1.001f, 0.f, 0.f}));
    const std::vector<glm::vec4> r = evaluate(cases);
    ASSERT_EQ(r.size(), cases.size());
    EXPECT_NEAR(r[0].x, kSize / 2, 1e-3f);
    EXPECT_NEAR(r[0].y, kSize / 2, 1e-3f);
    EXPECT_EQ(r[0].z, 1.f) << "the same point is kept";
    for (size_t i : {size_t(1), size_t(2), size_t(9)}) {
        EXPECT_EQ(r[i].x, -1.f) << "case " << i << " has no history pixel";
        EXPECT_EQ(r[i].y, -1.f) << "case " << i;
    }
    EXPECT_EQ(r[3].z, 0.f) << "a point 0.2 away (tolerance 0.05) is rejected";
    EXPECT_EQ(r[4].z, 1.f) << "a point 0.04 away (tolerance 0.05) is kept";
    EXPECT_EQ(r[5].z, 0.f) << "no surface stored: rejected";
    EXPECT_NEAR(r[6].w, 0.2f + (0.5f - 0.2f) * 0.25f, 1e-6f) << "mix(history, current, weight)";
    EXPECT_EQ(r[7].w, 1.f) << "V = 1 is not blended with a darker history";
    EXPECT_EQ(r[8].w, 0.4f) << "without a history V is its own";
}

// Random points around last frame's view, stored positions moved by random amounts, random blends:
// the GPU against a CPU twin (the reprojection in double; cases within 1e-3 pixels of the screen's
// edge or within 0.1 % of the tolerance are skipped: there float rounding may decide either way).
TEST(TemporalInclude, RandomCasesMatchCpuTwin) {
    CANOPY_REQUIRE_DEVICE();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f), v(0.f, 1.f);
    std::vector<Case> cases;
    for (int i = 0; i < 2000; ++i) {
        const glm::vec3 p(4.f * u(rng), 4.f * u(rng), 6.f * u(rng));
        const glm::vec3 offset = glm::vec3(u(rng), u(rng), u(rng)) * 0.1f * v(rng);
        cases.push_back({glm::vec4(p, kSize), glm::vec4(p + offset, v(rng) < 0.9f ? 1.f : 0.f), glm::vec4(kEye, 0.01f),
                         glm::vec4(v(rng) < 0.2f ? 1.f : v(rng), v(rng) < 0.2f ? -1.f : v(rng), v(rng), 0.f)});
    }
    const std::vector<glm::vec4> r = evaluate(cases);
    const glm::dmat4 m(previousViewProj());
    int compared = 0;
    for (size_t i = 0; i < cases.size(); ++i) {
        const Case& c = cases[i];
        const glm::dvec4 clip = m * glm::dvec4(glm::dvec3(c.point), 1.0);
        const glm::dvec2 pixel = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * double(kSize);
        const bool onScreen = clip.w > 0.0 && pixel.x >= 0.0 && pixel.y >= 0.0 && pixel.x < kSize && pixel.y < kSize;
        const double edge = std::min({pixel.x, pixel.y, kSize - pixel.x, kSize - pixel.y});
        if (clip.w > 1e-3 && std::fabs(edge) > 1e-3) {
            if (onScreen) {
                EXPECT_NEAR(r[i].x, pixel.x, 2e-3) << "case " << i;
                EXPECT_NEAR(r[i].y, pixel.y, 2e-3) << "case " << i;
            } else {
                EXPECT_EQ(r[i].x, -1.f) << "case " << i;
            }
        }
        const double tolerance = 0.01 * glm::distance(glm::dvec3(c.point), glm::dvec3(c.camera));
        const double moved = glm::distance(glm::dvec3(c.stored), glm::dvec3(c.point));
        if (std::fabs(moved - tolerance) > 1e-3 * tolerance) {
            EXPECT_EQ(r[i].z, c.stored.w > 0.5f && moved <= tolerance ? 1.f : 0.f) << "case " << i;
            ++compared;
        }
        const float current = c.blend.x, history = c.blend.y, weight = c.blend.z;
        const float blended = history < 0.f || current >= 0.999f ? current : history + (current - history) * weight;
        EXPECT_NEAR(r[i].w, blended, 1e-6f) << "case " << i;
    }
    EXPECT_GT(compared, 1900);
}
