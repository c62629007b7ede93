// Image-diff harness: compares a rendered image with a golden under ctest/golden/.
//   8-bit (tonemapped) images  -> ctest/golden/<name>.png, tolerance in 8-bit steps
//   float (linear) images      -> ctest/golden/<name>.exr, tolerance in linear units
// A pixel fails when any channel differs by more than maxAbsDiff; the image fails when more than
// maxFailingFraction of its pixels fail (or the sizes differ, or the golden is missing).
// On failure it writes <name>-actual.png/.exr, <name>-diff.png and <name>.json (max diff, failing
// fraction, tolerances) under $CANOPY_TEST_OUTPUT_DIR. Goldens are (re)written only when
// CANOPY_UPDATE_GOLDENS=1; a missing golden is otherwise a failure that says how to create it.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace canopy::test {

struct Tolerance {
    double maxAbsDiff = 4.0;           // 8-bit steps (PNG) or linear units (EXR)
    double maxFailingFraction = 0.005; // of all pixels
};

struct DiffResult {
    double maxDiff = 0.0;
    double failingFraction = 0.0;
    uint64_t failingPixels = 0;
};

::testing::AssertionResult compareToGolden(const std::string& name, uint32_t width, uint32_t height,
                                           const uint8_t* rgba8, const Tolerance& tolerance,
                                           DiffResult* result = nullptr);
::testing::AssertionResult compareToGolden(const std::string& name, uint32_t width, uint32_t height,
                                           const float* rgba, const Tolerance& tolerance,
                                           DiffResult* result = nullptr);

}  // namespace canopy::test
