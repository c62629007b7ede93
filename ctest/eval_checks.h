// gtest checks over the GPU evaluator of glsl/canopy_lighting.glsl (gpu_helpers.h ShadingEvaluator),
// shared by test_lighting_math and test_stiff_light. Header-only: canopy_test_support has no gtest.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "gpu_helpers.h"

namespace canopy::test {

// An analytic case: the GPU's x result against a value computed in double.
struct EvalExpect {
    EvalCase c;
    double expected;
    const char* what;
};

// Each result finite and within absTol + relTol |expected| of its analytic value.
inline void checkAgainstExpected(ShadingEvaluator& evaluator, const std::vector<EvalExpect>& expects, double relTol = 2e-6,
                                 double absTol = 2e-7) {
    std::vector<EvalCase> cases;
    for (const EvalExpect& e : expects) cases.push_back(e.c);
    const std::vector<glm::vec4> r = evaluator.run(cases);
    for (size_t i = 0; i < expects.size(); ++i) {
        const double got = r[2 * i].x;
        EXPECT_TRUE(std::isfinite(got)) << expects[i].what << ": not finite";
        EXPECT_NEAR(got, expects[i].expected, absTol + relTol * std::abs(expects[i].expected)) << expects[i].what;
    }
}

// Each result finite and in [0, upper]; within each consecutive run of `run` cases (one quantity
// growing: leaves in front, depth) no result brighter than the one before it.
inline void checkMonotoneRuns(ShadingEvaluator& evaluator, const std::vector<EvalCase>& cases, size_t run, const char* what,
                              float upper = std::numeric_limits<float>::infinity()) {
    const std::vector<glm::vec4> r = evaluator.run(cases);
    for (size_t i = 0; i < cases.size(); ++i) {
        const float v = r[2 * i].x;
        ASSERT_TRUE(std::isfinite(v)) << what << " case " << i;
        EXPECT_GE(v, 0.f) << what << " case " << i;
        EXPECT_LE(v, upper) << what << " case " << i;
        if (i % run != 0) {
            EXPECT_LE(v, r[2 * (i - 1)].x) << what << ": brighter at step " << i % run << " of run " << i / run;
        }
    }
}

}  // namespace canopy::test
