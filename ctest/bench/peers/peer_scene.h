// canopy_peers, CPU side: the scenes every method renders, the points where the light is compared,
// and the exact answer at those points (ctest/reference ray casting).
//
// Every method sees the same foliage (buildCanopyGeometry(scene, false): leaves, their
// transparencies and alpha masks). The wood (trunk, branches) is opaque; it is no method's business,
// so it reaches every method's result the same way, through one shared occluder depth map (see
// peer_gpu.h), as a host renders the trunk's sharp shadow (samples' "occluder map").
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "ray_cast.h"

namespace canopy::peers {

struct PeerScene {
    std::string name;                 // "default", "birch" or the glTF path given
    scene::Scene scene;
    scene::CanopyGeometry foliage;    // what every method's light pass draws
    std::vector<glm::dvec3> wood;     // trunk and branches, triangle list (3 corners each)
    double sceneAlpha = 0.3;          // mean leaf transparency: the receiver term's representative
};

// `which`: "default" (makeProceduralTree with `leaves` leaves, 0 = its default count), "birch"
// (ctest/data/birch/scene.gltf, found through CANOPY_ASSETS_DIR or the source tree), or a path to a
// .gltf/.glb. False with `error` naming the file and the problem.
bool loadPeerScene(const std::string& which, uint32_t leaves, PeerScene* out, std::string* error);

// PeerScene::wood of a scene: its Occluder primitives other than a ground plane, triangle list.
std::vector<glm::dvec3> woodTrianglesOf(const scene::Scene& s);

enum class PointKind : uint32_t { Leaf = 0, Ground = 1, Wood = 2 };

struct SamplePoint {
    glm::dvec3 position;
    PointKind kind = PointKind::Leaf;
    uint32_t leafId = 0;        // own leaf (excluded from its ray); 0 for receivers
    uint32_t woodTriangle = 0;  // own wood triangle + 1 (excluded from its ray); 0 otherwise
    double alpha = 0.3;         // own leaf's transparency; receivers: the scene's mean
    glm::dvec3 normal{0.0};     // leaves: the face normal of the triangle the point lies on (the stepped model's plane)
};

// The points of canopy_lighting_error (same generator, same seeds, same order): per leaf its centroid
// and `pointsPerLeaf` random points on it; a 64x64 grid on the ground y = 0 under the crown's shadow;
// `woodPoints` area-weighted random points on the wood lifted 1e-4 along the face normal. On masked
// leaves a point the mask cuts away is not on the leaf: it is drawn again (up to 16 times) or dropped.
struct PointSet {
    std::vector<SamplePoint> points;   // leaves first, then ground, then wood
    size_t leaves = 0, ground = 0, wood = 0;
};
PointSet makePoints(const PeerScene& s, const glm::dvec3& lightDirection, uint32_t pointsPerLeaf, uint32_t woodPoints);

// Exact transmittance from each point towards the light: the product of the transparencies of the
// distinct leaves the ray crosses where their alpha mask keeps the crossing (own leaf excluded), and
// 0 when it crosses wood. `foliageOnly` (optional) is the same without the wood.
class ExactReference {
public:
    explicit ExactReference(const PeerScene& s);
    void transmittance(const glm::dvec3& lightDirection, const std::vector<SamplePoint>& points,
                       std::vector<double>* withWood, std::vector<double>* foliageOnly = nullptr) const;
    // Crossings nearer than this along the ray are not counted. Points with no leaf id (an AOV's
    // positions, canopy_picture's peers) leave their own surface there, within float precision.
    void setSelfDistance(double metres) { selfDistance_ = metres; }

private:
    double selfDistance_ = 1e-9;
    const PeerScene& scene_;
    std::vector<reference::Triangle> triangles_;   // foliage (leafId > 0) then wood (leafId 0)
    size_t foliageTriangles_ = 0;
};

// True when the alpha mask keeps the point of foliage triangle `triangle` at barycentrics (u, v) of
// its second and third corners (bilinear mask lookup, clamp to edge, as the GPU's linear sampler).
bool maskKeeps(const scene::CanopyGeometry& g, uint32_t triangle, double u, double v);

}  // namespace canopy::peers
