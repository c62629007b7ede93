// One frame of the sample renderer for a test: its image and its statistics (features, resources,
// timings). A failed render or a non-finite value in the image fails the calling test.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "scene_renderer.h"
#include "test_host.h"

namespace canopy::test {

struct RenderedFrame {
    render::RenderedImage image;
    render::RenderStats stats;
};

inline RenderedFrame renderFrameOrFail(const scene::Scene& scene, const render::RenderSettings& settings) {
    RenderedFrame f;
    std::string error;
    EXPECT_TRUE(render::renderScene(*testHost(), scene, settings, &f.image, &f.stats, &error)) << error;
    EXPECT_EQ(f.image.nonFiniteValues, 0u);
    return f;
}

}  // namespace canopy::test
