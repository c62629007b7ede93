// One frame of the sample renderer for a test: its image and its statistics (features, resources,
// timings). A failed render or a non-finite value in the image fails the calling test. And the
// small settings the render tests start from.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include <glm/glm.hpp>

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

// A small render: the image and map sizes given, everything else the renderer's defaults.
inline render::RenderSettings smallRender(uint32_t width, uint32_t height, uint32_t lightMapSize,
                                          uint32_t shadowMapSize = render::RenderSettings{}.shadowMapSize) {
    render::RenderSettings s;
    s.width = width, s.height = height;
    s.lightMapSize = lightMapSize, s.shadowMapSize = shadowMapSize;
    return s;
}

// A forest as the light map alone shows it: three cascades of 256^2 (the flattened scene would get
// one fitted map), direct light only (no bake: the picture is the light map's), seen from `camera`.
inline render::RenderSettings directForestView(uint32_t width, uint32_t height, glm::vec3 camera, glm::vec3 target,
                                               uint32_t shadowMapSize = render::RenderSettings{}.shadowMapSize) {
    render::RenderSettings s = smallRender(width, height, 256, shadowMapSize);
    s.cascades = 3;
    s.terms = render::Terms::Direct;
    s.cameraPosition = camera;
    s.cameraTarget = target;
    return s;
}

}  // namespace canopy::test
