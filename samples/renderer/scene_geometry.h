// The CPU side of a scene as the renderer draws it: one interleaved vertex stream, one index
// stream and one draw per primitive (its push constants, texture and class), plus the bounds the
// cameras and the light fit need. Built once per scene; checked here (bad indices, non-finite
// positions) so that nothing later can read out of range.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "shader_interface.h"

namespace canopy::render {

struct Draw {
    uint32_t firstIndex = 0, indexCount = 0;
    int32_t vertexOffset = 0;
    int texture = -1;    // scene texture index, -1 = none
    uint32_t primitive = 0;  // the scene primitive drawn (Scene::primitives index)
    DrawPush push{};
    scene::SurfaceClass surface = scene::SurfaceClass::Receiver;
    bool caster = false;  // drawn into the depth shadow map
    bool isLeaf() const { return surface == scene::SurfaceClass::Foliage; }
};

struct Bounds {
    glm::vec3 lo{INFINITY}, hi{-INFINITY};
    bool empty() const { return !(lo.x <= hi.x); }
    void add(const glm::vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
};

struct SceneCounts {
    size_t primitives = 0, triangles = 0, foliageTriangles = 0, leaves = 0, textures = 0;
};

struct PackedScene {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices;
    std::vector<Draw> draws;
    std::vector<int> usedTextures;  // scene texture indices some draw samples, in first-use order
    Bounds casters, all;
    SceneCounts counts;
};

// `canopyLighting` decides which draws cast into the depth shadow map: every non-receiver in the
// baseline, the occluders only under Canopy lighting (foliage shadows come from the light map).
// False with `error` naming the primitive when the scene is malformed or has no triangle.
bool packScene(const scene::Scene& scene, bool canopyLighting, PackedScene* packed, std::string* error);

}  // namespace canopy::render
