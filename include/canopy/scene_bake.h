// The bake driver (canopy::scene): a scene's per-vertex foliage ambient, paper sect. 3.1 + Eq. 3, on
// the host's device. One call runs the whole chain that `canopy bake`, `canopy render`'s render-time
// bake and an engine's asset tool need:
//
//   scene -> bake geometry (buildCanopyGeometry: foliage + occluders, alpha masks)
//         -> createBake / recordBake (into the host's command buffer, submitted by the host) / readBakeCounts
//         -> per-leaf LeafSample (vector area, mask coverage, transparency from the leaf's own triangles)
//         -> canopy::computeAmbient (Eq. 3, canopy/ambient.h)
//         -> Primitive::ambientFront / ambientBack / visibility of every foliage vertex.
//
// The host owns the device, as with every Canopy call: it passes its canopy::Context and a function
// that records into one of its command buffers, submits it and waits. Nothing here creates a device,
// a queue or a command buffer.
//
// Colours of Eq. 3: I = I' = the environment (SceneBakeSettings::environment, else the constant
// ambientColor, by default kDefaultAmbientColor, the sky the samples' renderer lights with); C and C'
// = the leaf material's base colour factor (linear RGB) unless frontColor / backColor are given.
// The baked A therefore already holds the base colour factor: a renderer modulates it by the base
// colour texture only (as the samples' renderer does).
#pragma once

#include <canopy/ambient.h>
#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace canopy::scene {

// The host's submission: call `record` with one of the host's command buffers (begun, outside a
// render pass), end and submit it, and wait until it has completed. Return false with *error
// naming the problem when any of that failed.
using SubmitAndWait = std::function<bool(const std::function<void(VkCommandBuffer)>& record, std::string* error)>;

struct SceneBakeSettings {
    uint32_t resolution = 256;      // N per cube face (16..4096)
    uint32_t supersample = 1;       // s (>= 1, N * s <= 8192)
    uint32_t maskSize = 256;        // alpha masks resampled to maskSize^2 (1..4096)
    double exponent = 1.0;          // n of Eq. 3 (finite, > 0)
    Normalisation normalisation = Normalisation::PerLeaf;
    double referenceCount = 0.0;    // Paper normalisation: V0 (0 = the median leaf)
    glm::dvec3 ambientColor = glm::dvec3(kDefaultAmbientColor);   // constant I = I'
    const Environment* environment = nullptr;                      // replaces ambientColor when set
    std::optional<glm::dvec3> frontColor, backColor;               // C, C'; unset: the base colour factor
    // The physical leaf's leaf-to-leaf light on top of Eq. 3 (canopy::leafBounceRadiance; docs/bake.md,
    // "The leaf-to-leaf light"): each side's blocked sky 1 - (V/V0)^n gets the crown's mean leaf
    // radiance. Off: Eq. 3 as the paper has it (`canopy bake`, the paper's leaf, the bake's tests).
    bool leafBounce = false;
    // With leafBounce: > 0 = each side's leaf light from the leaves it sees (canopy/leaf_neighbours.h:
    // this many rays per side, Jacobi sweeps over the lists; docs/bake.md, "Which leaves a leaf sees");
    // 0 = the mean field alone. At most kMaxNeighbourRays.
    uint32_t leafNeighbourRays = 0;
    // Diagnostics (canopy/diagnostics.h): also time a plain copy of the ID layers, the yardstick of
    // the count pass (SceneBakeResult::idCopyNs).
    bool timeIdCopy = false;
    // Optional progress lines (what is about to happen), for tools that show them.
    std::function<void(const std::string&)> progress;
};

struct SceneBakeResult {
    uint32_t leafCount = 0;
    std::vector<LeafSample> samples;    // per leaf (id - 1): visible counts, vector area, mask coverage, alpha
    std::vector<AmbientTerm> terms;     // per leaf: A of each side with C, C' applied (the values written per vertex)
    BakeFraming framing{};              // of the (first) bake set
    double rasterNs = 0.0, countNs = 0.0, idCopyNs = 0.0;   // GPU times summed over the bake sets (idCopyNs only with timeIdCopy)
    double wallMs = 0.0;                                     // the whole call, CPU wall clock
};

// Bakes `scene`'s foliage (which must have leaves; occluders are part of the bake set) and writes
// the per-vertex attributes of every foliage primitive; afterwards scene.hasBakedAmbient() is true.
// An instanced scene (Scene::instanceSets) is baked per tree asset: each instance set once, in
// object space, with its own occluders only, its instances sharing the result (neighbouring trees
// do not darken each other's ambient: docs/bake.md); the world-space primitives are one more set.
// On failure returns the Result with *error naming the setting or the step that failed, and leaves
// the scene unchanged. `result` may be null. Never throws.
Result bakeScene(Context* context, const SubmitAndWait& submitAndWait, Scene& scene, const SceneBakeSettings& settings,
                 SceneBakeResult* result, std::string* error);

// The CPU half of bakeScene for counts a bake already made (a host that keeps its own Bake, e.g. one
// over host buffers re-recorded at every pose of the wind, docs/wind.md): per-leaf samples from
// `scene`'s own triangles (its current, posed positions), Eq. 3, and the per-vertex write-back.
// `geometry` is buildCanopyGeometry(scene, true, settings.maskSize) (its masks and mask layers),
// `counts` readBakeCounts' 2 per leaf, `framing` the bake's. result->rasterNs etc. are left 0.
Result ambientFromCounts(Scene& scene, const CanopyGeometry& geometry, const std::vector<uint32_t>& counts, const BakeFraming& framing,
                         const SceneBakeSettings& settings, SceneBakeResult* result, std::string* error);

}  // namespace canopy::scene
