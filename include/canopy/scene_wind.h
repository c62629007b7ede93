// Wind data of a scene (canopy::scene): the per-vertex weights glsl/canopy_wind.glsl reads, computed
// from the tree itself, and the scene posed on the CPU by the shaders' twin (canopy/wind.h).
//
// The weights (canopy_layouts.h, WindVertex), from geometry only, so they work for the procedural tree
// and for any glTF tree:
//   * the root: the lowest point of the occluders (trunk and branches; the foliage when there are
//     none), at the middle of the extent of the occluder vertices within 2% of the tree's height of it;
//   * trunk reach h^2 / H: h the height above the root, H the tree's height (root to the highest
//     foliage or occluder vertex), so the trunk bends more the higher it is, quadratically;
//   * branch reach: the distance from the vertical axis through the root (along a branch growing out
//     of the trunk, the distance along it); branch phase: the azimuth about that axis (a branch and the
//     leaves about it move together, the crown's sides out of phase);
//   * leaves: every vertex of a leaf takes its trunk and branch terms from the leaf's pivot -- the
//     leaf's vertex nearest the trunk axis, where it hangs -- so the leaf moves rigidly with its branch
//     and flutters about the pivot (flutter weight 1, a phase per leaf from its id);
//   * receivers (the ground) get zero weights: they never move.
// One tree per scene: a scene of several trees (a glTF forest flattened to world space) gets one root
// for all of them; the forest path is a foliage mesh per asset in object space, weighted once.
#pragma once

#include <canopy/canopy_layouts.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <vector>

namespace canopy::scene {

struct SceneWind {
    // Parallel to Scene::primitives: one WindVertex per vertex (empty for primitives without positions).
    std::vector<std::vector<layout::WindVertex>> primitives;
    glm::vec3 root{0.f};
    float height = 0.f;
    bool empty() const { return primitives.empty(); }
};

SceneWind computeWindWeights(const Scene& scene);

// The WindVertex records of `geometry`'s vertices (buildCanopyGeometry's order, primitiveFirstVertex)
// into geometry.wind, so that geometry.geometry() hands the light pass GeometryDesc::wind.
void attachWind(CanopyGeometry& geometry, const Scene& scene, const SceneWind& wind);

// The scene at the pose of `wind` (world space: the object -> world rows are the identity, as the
// samples' renderer and the single-tree light pass draw it): every position through wind::pose, the
// twin of canopyWindPose. Normals, texcoords, leaves and baked data are kept (the renderer shades
// posed leaves with their rest normals too). `wind` must pass wind::problem.
Scene poseScene(const Scene& scene, const SceneWind& weights, const WindDesc& wind);
// The same for one primitive's positions (weights of that primitive), in place.
void posePositions(std::vector<glm::vec3>& positions, const std::vector<layout::WindVertex>& weights, const WindDesc& wind);

}  // namespace canopy::scene
