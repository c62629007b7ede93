// The camera: the default framing of a scene, the projection conventions (Vulkan clip space) and
// the view-projection of a frame.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <string>

namespace canopy::render {

struct Camera {
    glm::vec3 position{0.f}, target{0.f}, up{0.f, 1.f, 0.f};
    float fovYDegrees = 40.f;
};

// Bounds of every primitive's finite positions (all classes; instanced primitives through their
// transforms); false when the scene has no vertex.
bool sceneBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi);

// What the default camera frames: the tree (foliage + occluders) and the part of the receivers
// under it, i.e. receiver triangles clipped to the tree's footprint in x/z and below its top. A
// trunk classified as a receiver is inside that part, so it is never cut off, while a large ground
// plane adds only the patch under the tree (it would otherwise leave the tree a speck). Without
// foliage or occluders: the whole scene. False when the scene has no vertex.
bool framingBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi);

// A 3/4 view from the front-right, somewhat above, at the distance where framingBounds' bounding
// sphere fits both fields of view; +Y up.
Camera defaultCamera(const scene::Scene& scene, float aspect, float fovYDegrees = 40.f);

// The default camera with the position/target overrides applied; false with `error` when they are
// not finite or coincide. Looking straight up or down, `up` becomes -Z.
bool resolveCamera(Camera camera, const glm::vec3* position, const glm::vec3* target, Camera* out, std::string* error);

// Vulkan clip conventions: y down in NDC (so +Y world is up in the image), depth in [0, 1].
glm::mat4 perspectiveVk(float fovY, float aspect, float zNear, float zFar);
// View-space box -> x,y in [-1,1] (map uv = ndc * 0.5 + 0.5, no flip), depth in [0,1] over -z in [n,f].
glm::mat4 orthoVk(float l, float r, float b, float t, float n, float f);

// The near and far planes cameraViewProj uses: fitted to the sphere around the scene's bounds.
void cameraDepthRange(const Camera& camera, const glm::vec3& sceneLo, const glm::vec3& sceneHi, float* zNear, float* zFar);
// World -> clip of `camera`, near and far planes fitted to the sphere around the scene's bounds.
glm::mat4 cameraViewProj(const Camera& camera, float aspect, const glm::vec3& sceneLo, const glm::vec3& sceneHi);

bool isFinite(const glm::vec3& v);

// The six planes of a world -> clip matrix's view volume (Vulkan clip: depth in [0, 1]), each
// (n, d) with n . p + d >= 0 inside (n not normalised: holds() scales the radius by |n|).
struct ViewFrustum {
    glm::vec4 planes[6];
    // Whether a sphere reaches inside (conservative: a sphere near a corner may be kept).
    bool holds(const glm::vec3& centre, float radius) const;
    // Whether a capsule (the segment a-b swept by a sphere of `radius`) reaches inside (conservative
    // as holds(): a capsule outside near a corner may be kept).
    bool holdsCapsule(const glm::vec3& a, const glm::vec3& b, float radius) const;
};
ViewFrustum viewFrustum(const glm::mat4& viewProj);
// The world sphere that holds object box [lo, hi] under the 3x4 affine rows (object -> world).
void instanceSphere(const glm::vec4 rows[3], const glm::vec3& lo, const glm::vec3& hi, glm::vec3* centre, float* radius);

}  // namespace canopy::render
