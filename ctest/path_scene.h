// A scene model as the reference path tracer sees it (ctest/reference/path_tracer.h; docs/picture.md):
// every surface (receivers too) from test::castersOf, each triangle a PathSurface from its material,
// and the tint that varies the albedo over a triangle as the renderer's shading does. Reads the scene
// model only; no module code decides anything here.
//
// The albedo C at a hit is baseColor factor x base-colour texture x COLOR_0 (glTF's definition):
//   * the texture at the material's uvs (scene::baseColorTexcoords: its TEXCOORD set and
//     KHR_texture_transform), its 8-bit sRGB texels decoded to linear and filtered bilinearly with
//     repeat, as the renderer's R8G8B8A8_SRGB image and its linear, repeating sampler do (no mips);
//   * COLOR_0's rgb interpolated over the triangle.
// Leaves: R = C, T = t C (t the leaf's transparency: the leaf Canopy's Eq. 3 bake assumes); the rest
// opaque Lambert R = C.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "path_tracer.h"

namespace canopy::test {

struct PathScene {
    std::unique_ptr<reference::LightCasters> geometry;
    std::vector<reference::PathSurface> surfaces;  // the material's factors, by Triangle::index
    reference::PathTint tint;                      // texture x COLOR_0 at a hit; null when no triangle has either
    reference::PathShadingNormal shadingNormal;    // NORMAL at a hit (pathSceneOf's shadingNormals); else null
    size_t texturedTriangles = 0, colouredTriangles = 0;
};

// shadingNormals: the lobes follow each primitive's NORMAL interpolated over the triangle (as the
// renderer shades), where the primitive has normals of its vertex count; otherwise (the default) every
// surface scatters about its triangle's plane, the physical thin leaf.
PathScene pathSceneOf(const scene::Scene& scene, bool shadingNormals = false);

// The linear colour of an 8-bit sRGB value (IEC 61966-2-1), as a Vulkan SRGB format decodes it.
double srgbToLinear(uint8_t value);
// The texture's linear rgb at uv: bilinear over the four nearest texel centres, wrapping (repeat).
glm::dvec3 bilinearLinearRgb(const scene::Texture& texture, glm::dvec2 uv);

}  // namespace canopy::test
