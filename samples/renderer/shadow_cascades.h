// The fit of the renderer's depth shadow map (the baseline's shadow, Canopy's occluder shadows):
// one layer fitted to the casters along the light (a single tree), or cascades that follow the
// camera the way Canopy's light map does (a forest: the same split scheme, each cascade the
// bounding sphere of its frustum part, snapped to whole texels in a basis from the light direction
// alone), so the two are compared with the same cascades and map budget.
#pragma once

#include <canopy/canopy.h>
#include <glm/glm.hpp>

#include <cstdint>

#include "scene_geometry.h"
#include "shader_interface.h"

namespace canopy::render {

struct ShadowCascades {
    uint32_t count = 1;
    glm::mat4 viewProj[kMaxShadowCascades]{glm::mat4(1.f), glm::mat4(1.f), glm::mat4(1.f), glm::mat4(1.f)};
    glm::vec4 params[kMaxShadowCascades]{};  // FrameUniforms::shadowParams: normal offset, bias, texel uv, margin
};

// The frustum the cascades follow (world units): the camera, its view direction and projection, and
// how far shadows reach.
struct CascadeView {
    glm::vec3 position{0.f}, forward{0.f, 0.f, -1.f};
    float tanHalfFovY = 0.4f, aspect = 1.f;
    float nearDistance = 0.1f, shadowDistance = 100.f;
    float splitLambda = 0.75f;  // as canopy::CascadeCamera
    float innerCascadesReach = 0.f;  // as canopy::CascadeCamera (0: the splits follow shadowDistance)
};

// The module's camera for `view` (the same splits in the light map and the depth map).
canopy::CascadeCamera cascadeCamera(const CascadeView& view);

// One layer: x/y fitted to `casters` (all scene bounds when empty), depth to `all`.
ShadowCascades fitShadowMap(const glm::vec3& toLight, const Bounds& casters, const Bounds& all, uint32_t mapSize);
// `count` cascades of `view`, depth fitted to `all` (every caster and receiver).
ShadowCascades fitShadowCascades(const glm::vec3& toLight, const CascadeView& view, const Bounds& all, uint32_t mapSize,
                                 uint32_t count);

}  // namespace canopy::render
