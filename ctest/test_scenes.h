// Hand-made scenes for the renderer's tests, independent of the procedural generator: a small
// tree (trunk box, leaf quads with an alpha-masked texture, optional ground) and quads to build
// analytic scenes from.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>

namespace canopy::test {

// Appends the quad origin, origin + u, origin + u + v, origin + v (two triangles, texcoords
// (0,1) (1,1) (1,0) (0,0), every vertex with `normal`) to `p`.
void addQuad(scene::Primitive& p, glm::vec3 origin, glm::vec3 u, glm::vec3 v, glm::vec3 normal);
// One quad as a primitive of its own, its normal u x v.
scene::Primitive quadPrimitive(const char* name, scene::SurfaceClass surface, int material, glm::vec3 origin, glm::vec3 u,
                               glm::vec3 v);

// A trunk box (occluder, 0.3 wide, 3.2 tall, standing on y = 0), `leafCount` leaf quads (0.4 wide,
// alpha-masked 16x16 texture) in an ellipsoidal crown around (0, 3.8, 0), and optionally a 10x10
// ground at y = 0. Materials: 0 bark, 1 leaf, 2 ground. Deterministic for a seed.
scene::Scene makeTestTree(uint32_t leafCount = 300, uint32_t seed = 7, bool ground = true);

}  // namespace canopy::test
