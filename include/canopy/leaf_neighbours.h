// Which leaves each leaf side sees, and the light they send each other over those lists (issue 23
// item 3; docs/bake.md, "Which leaves a leaf sees").
//
// The bake's mean field (canopy::leafBounceField) gives every blocked direction of every side the
// crown's mean leaf radiance: a shaded leaf, whose neighbours are shaded too, gets the same leaf light
// as a lit one. Here each side casts cosine-distributed rays over its hemisphere against the bake
// set's leaves and occluders and keeps the leaf sides they meet with their share of its view; a few
// Jacobi sweeps over those lists then give each side the light its own neighbours send.
//
// CPU only, deterministic (a fixed low-discrepancy sequence per side, no clock, no threads).
#pragma once

#include <canopy/ambient.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace canopy::scene {

inline constexpr uint32_t kMaxNeighbourRays = 65536;   // per side; a bake setting above it is refused

struct LeafNeighbourSettings {
    uint32_t raysPerSide = 64;     // cosine-distributed rays from points spread over the side
    uint32_t maxNeighbours = 16;   // K: entries kept per side (the strongest; the rest's share goes to them)
    uint32_t seed = 1;             // rotates every side's sequence: another seed, another sampling
};

// Where one of a side's rays met wood or the ground: what the sun there needs (neighbourSun).
struct SurfaceHit {
    glm::vec3 point{0.f};
    glm::vec3 normal{0.f};   // unit, facing the side whose ray met it
    glm::vec3 albedo{0.f};   // its material's base colour factor
};

// One neighbour of a side: the leaf side it sees and the part of its cosine-weighted view it fills.
struct NeighbourEntry {
    uint32_t side = 0;     // 2 (leaf id - 1) + (0: the leaf's front, 1: its back)
    float weight = 0.f;    // in (0, 1]
};

// Per side s = 2 (leaf id - 1) + (0 front, 1 back); a leaf's front faces along its vector area
// (the sum of its triangles' counter-clockwise normals, as the bake's LeafSample::normal).
struct LeafNeighbourLists {
    std::vector<float> sky;                // the part of the side's cosine-weighted view open to the sky
    std::vector<float> leafShare;          // the part that meets leaves (the entries' weights sum to it)
    // The rest meets wood or ground: their base colour factors, each weighted by its part of the view.
    std::vector<glm::vec3> surfaceAlbedo;
    std::vector<uint32_t> first;           // sides + 1 offsets: side s's entries are [first[s], first[s + 1])
    std::vector<NeighbourEntry> entries;
    // Each ray that met wood or ground, per side: side s's are [surfaceFirst[s], surfaceFirst[s + 1]),
    // each a part rayWeight of its view (empty for lists written without rays: no sun on them).
    std::vector<uint32_t> surfaceFirst;
    std::vector<SurfaceHit> surfaceHits;
    float rayWeight = 0.f;
    size_t sideCount() const { return sky.size(); }
};

// The lists of every leaf of `scene` (its foliage primitives, leaf of a triangle = the leaf of its first
// vertex, as the bake counts it); its occluders and receivers (wood, the ground) block rays and are no
// neighbour: what a side sees of them is kept as their albedo (surfaceAlbedo). `coverage[leaf id - 1]`
// (the alpha mask's kept part, 1 where shorter) is the chance a ray stops at that leaf: the rest passes
// through its holes. A ray never meets its own leaf. A leaf without area gets sky 0 and no entries.
LeafNeighbourLists leafNeighbourLists(const Scene& scene, std::span<const double> coverage, const LeafNeighbourSettings& settings);

struct NeighbourSweeps {
    uint32_t sweeps = 0;      // Jacobi sweeps run
    double change = 0.0;      // the last sweep's largest change of a side's gathered light
};

// The leaf light each side receives through its blocked part, per side (as the lists): the sides'
// sources `leaves[l].front.sky` / `.back.sky` (the light they get straight) and their R and T (clamped
// as canopy::leafBounceField clamps them) define what each side sends out, R of its own irradiance and
// T of the other side's, with irradiance = source + gathered. A side's blocked part b = 1 - open is
// split as its rays found it (b / (1 - sky) times each part: exactly the rays' parts when open is the
// rays' sky): the leaves' share among its entries, wood and ground's as surfaceAlbedo x
// `surfaceRadiance` (what a white surface there sends: the sky's radiance for a surface under the open
// sky). A side with b > 0 whose rays all escaped gets b x `fallbackRadiance` (the mean field's L).
// Sweeps until the largest change is under 1e-9 of the largest gathered light, at most `maxSweeps`.
// `surfaceLight`, when given (per side), replaces surfaceAlbedo x surfaceRadiance: what the wood and
// the ground the side's rays met send it, weighted by their part of its view.
std::vector<glm::dvec3> gatherNeighbourLight(const LeafNeighbourLists& lists, std::span<const BounceLeaf> leaves,
                                             const glm::dvec3& fallbackRadiance, const glm::dvec3& surfaceRadiance,
                                             uint32_t maxSweeps = 500, NeighbourSweeps* report = nullptr,
                                             std::span<const glm::dvec3> surfaceLight = {});

// What a gather with another source needs, kept with the bake's record (LeafBounceRecord::network).
struct LeafLightNetwork {
    LeafNeighbourLists lists;
    std::vector<BounceLeaf> leaves;   // per leaf (id - 1): each side's R and T as the sky's gather used them
    std::vector<double> coverage;     // per leaf: its mask's kept part
};

// The sun's light the leaves scatter onto each side (per side, as the lists), per unit of the sun's
// irradiance on a surface facing it (the direct term's n.l V): each side's first scatter is
// max(0, n.l) times the part of `raysPerLeaf` rays from points spread over its leaf toward the sun
// that meet no wood and pass every leaf (through its holes, by its coverage); the gather over the
// lists with that as the sources then gives what reaches each side from its neighbours, every order
// of scattering included; the wood and the ground a side's rays met (LeafNeighbourLists::surfaceHits)
// send their albedo x the sun at the hit point: max(0, n.l) times the part of one ray toward the sun
// that meets no wood and passes every leaf (through its holes, by its coverage) — under the crown the
// ground is partly shadowed. The light the leaves scatter onto the ground is not in it. `toLight` need
// not be unit; zero gives zeros. `scene` is the scene the network was baked from.
std::vector<glm::dvec3> neighbourSun(const Scene& scene, const LeafLightNetwork& network, const glm::dvec3& toLight,
                                     uint32_t raysPerLeaf = 16);

// neighbourSun for any number of light directions, the bake set's rays (its grids and leaf shapes) made
// once: the renderer keeps one for a light that moves (samples/renderer/crown_bounce.h). It copies the
// scene's triangles and shares the network, so neither the scene nor the caller's pointer need outlive it.
class NeighbourSunCaster {
public:
    NeighbourSunCaster(const Scene& scene, std::shared_ptr<const LeafLightNetwork> network);
    ~NeighbourSunCaster();
    NeighbourSunCaster(const NeighbourSunCaster&) = delete;
    NeighbourSunCaster& operator=(const NeighbourSunCaster&) = delete;
    // neighbourSun(scene, network, toLight, raysPerLeaf), the same values.
    std::vector<glm::dvec3> sun(const glm::dvec3& toLight, uint32_t raysPerLeaf = 16) const;

private:
    struct Rays;
    std::unique_ptr<const Rays> rays_;
    std::shared_ptr<const LeafLightNetwork> network_;
};

}  // namespace canopy::scene
