// What a pass needs to draw the scene: the draws, the buffers and texture sets they read, the
// layouts and pipelines they bind. Built once by the SceneRenderer from its parts.
#pragma once

#include "pipelines.h"
#include "scene_geometry.h"
#include "scene_resources.h"

namespace canopy::render {

struct SceneDrawing {
    const PackedScene& packed;
    const SceneResources& resources;
    const SceneLayouts& layouts;
    const ScenePipelines& pipelines;
};

// Viewport and scissor covering `extent`.
inline void setViewport(VkCommandBuffer cmd, VkExtent2D extent) {
    const VkViewport viewport{0.f, 0.f, float(extent.width), float(extent.height), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, extent};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
}

}  // namespace canopy::render
