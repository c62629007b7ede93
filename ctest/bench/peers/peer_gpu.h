// canopy_peers, GPU side: Canopy's light pass (the library's own) and the peers' light passes
// written here from their papers, on the same foliage vertex stream, alpha masks, transparency,
// light matrix (LightMapInfo::worldToLight) and map size; one shared occluder depth map of the
// wood; and the evaluator that reads each method's maps at the sample points (peers_eval.comp).
#pragma once

#include <canopy/canopy.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "peer_scene.h"
#include "vulkan_host.h"

namespace canopy::peers {

// Shared with peers.glsl (kPeer*): the kTechnique specialisation constant of peers_eval.comp.
// WoodOnly is no method: transmittance 1 times the wood's shadow (the floor every method shares).
enum class Technique : uint32_t {
    Canopy = 0, DepthPcf = 1, OpacitySlices = 2, DeepOpacity = 3, Fourier = 4, WoodOnly = 5,
    Moments = 6, Hashed = 7, HashedTemporal = 8
};

// One row of the comparison. To add a Canopy variant (another model of canopy_lighting.glsl, or a
// light pass built with another LightPassDesc), add a row here with its own `parameter` (the model
// id peers_eval.comp switches on) and, when the pass differs, a `configure` hook: rows with the same
// hook share one Canopy pass.
struct MethodSpec {
    const char* name;       // key in the tool's output and the report (`method=`)
    const char* label;      // for tables
    Technique technique;
    uint32_t parameter;     // Canopy: model id (0 transmittance, 1 Eq. 4, 2 stepped); OpacitySlices: K; DeepOpacity: layers;
                            // Fourier: coefficients; Moments (always 4): 0 the lower bound, 1 between the bounds with
                            // PeerOptions::momentOverestimation; Hashed: 1 (one frame); HashedTemporal: frames in its window
    void (*configure)(LightPassDesc*) = nullptr;  // Canopy only: changes to the default LightPassDesc
};
const std::vector<MethodSpec>& allMethods();

struct MethodCost {
    uint32_t passes;         // raster passes over the foliage
    uint32_t targets;        // render targets written (colour layers + depth)
    uint32_t bytesPerTexel;  // map memory per texel
};
// `colourTexelBytes`: bytes of one RGBA texel of the peers' colour maps (8 for RGBA16F, 16 for RGBA32F).
MethodCost costOf(const MethodSpec& m, uint32_t colourTexelBytes);

struct PeerOptions {
    uint32_t firstSize = 1024;     // map size the passes are created with
    bool sixteenBitMaps = true;    // the peers' colour maps in RGBA16F (else RGBA32F)
    float deepLayerSize = 0.08f;   // deep opacity maps: layer thickness in light-clip depth (the map's z spans [0, 1])
    float momentOverestimation = 0.25f;  // moment_shadow_maps_4_interp: G = lower bound + this x the weight at the point
    float biasTexels = 2.f;        // depth maps' lookup bias: this many texel widths of depth (slope 1)
    float slopeBias = 2.f;         // depth maps' slope-scaled raster bias (depthBiasSlopeFactor)
};

// What the lookups need besides the maps: the depth maps' bias in their own clip depth
// (PeerOptions::biasTexels texel widths), the deep opacity maps' layer size and the interpolating moment
// maps' overestimation weight.
struct LookupParams {
    float depthBias, woodBias, deepLayerSize, momentOverestimation;
};

// An orthographic world -> clip matrix (column-major, z in [0, 1]) along `direction` fitted to a box:
// the occluder map's projection (Canopy's is the library's own).
void fitOrthographic(const glm::dvec3& direction, const glm::dvec3& lo, const glm::dvec3& hi, float out[16]);

// The images the evaluator binds for one method (views in SHADER_READ_ONLY_OPTIMAL; null = unused).
struct MethodImages {
    VkImageView layered = VK_NULL_HANDLE;   // 2D array view
    VkImageView depth = VK_NULL_HANDLE;
    VkImageView canopy = VK_NULL_HANDLE;
};

// Every method's light pass at one map size. Not thread-safe; every call submits and waits.
class PeerPasses {
public:
    // Creates one Canopy light pass per distinct MethodSpec::configure among `methods` (at least one
    // Canopy method is needed: its projection is everyone's).
    PeerPasses(host::VulkanHost& host, Context* context, const PeerScene& scene, const std::vector<MethodSpec>& methods,
               const PeerOptions& options);
    ~PeerPasses();
    PeerPasses(const PeerPasses&) = delete;
    PeerPasses& operator=(const PeerPasses&) = delete;

    bool ok() const { return ok_; }
    // New map size for every method and the occluder map; refits Canopy's projection.
    bool resize(uint32_t size);
    // The light for every following render: Canopy's setLight (its matrix is then everyone's), the
    // occluder map's own fit, and the occluder map rendered (woodNanoseconds()).
    bool setLight(const glm::dvec3& direction);
    double woodNanoseconds() const { return woodNs_; }
    LookupParams lookupParams() const;
    const float* worldToLight() const { return worldToLight_; }
    const float* worldToWood() const { return worldToWood_; }
    uint32_t size() const { return size_; }
    bool canopyInitByDraw() const;

    // Renders `method`'s light pass(es) with the current light; GPU time in ns, -1 on failure.
    double render(const MethodSpec& method);
    // The frame whose hash seed hashed_shadow_map_temporal's next render uses (the plain hashed map
    // keeps seed 0: it is stable from frame to frame).
    void setFrame(uint32_t frame) { frame_ = frame; }
    MethodImages images(const MethodSpec& method) const;
    VkImageView woodView() const;
    VkSampler sampler() const;  // nearest, clamp: how every map is read

private:
    double renderWood();
    struct Impl;
    std::unique_ptr<Impl> impl_;
    bool ok_ = false;
    uint32_t size_ = 0;
    glm::dvec3 direction_{0, -1, 0};
    bool haveLight_ = false;
    double woodNs_ = -1.0;
    uint32_t frame_ = 0;
    float worldToLight_[16] = {};
    float worldToWood_[16] = {};
};

// Lookups at the sample points. The points are uploaded once.
class PeerEvaluator {
public:
    // `sceneAlpha`: the scene's mean leaf transparency, which the stepped model's leaves in front take
    // (as the renderer's scene_main.frag and canopy_lighting_error do).
    PeerEvaluator(host::VulkanHost& host, const std::vector<SamplePoint>& points, uint32_t maxInvocations, double sceneAlpha);
    ~PeerEvaluator();
    PeerEvaluator(const PeerEvaluator&) = delete;
    PeerEvaluator& operator=(const PeerEvaluator&) = delete;

    // The transmittance `method` gives at every point from `passes`' maps, times the wood's shadow
    // (the shared occluder map) when `applyWood`.
    bool evaluate(const MethodSpec& method, const PeerPasses& passes, bool applyWood, std::vector<float>* out);
    // GPU time in ns of `invocations` lookups of `method` alone (no wood term), -1 on failure.
    double timeShading(const MethodSpec& method, const PeerPasses& passes, uint32_t invocations);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// hashed_shadow_map_temporal as an engine's temporal accumulation (TAA) sees it: each frame its pass
// is rendered with that frame's seed and looked up, and the value is the mean over the last
// MethodSpec::parameter frames (a box window).
class TemporalWindow {
public:
    void clear() { frames_.clear(); }
    // Renders and evaluates `method` with seed `frame`; `out` = the mean of the window's frames.
    bool frame(PeerPasses& passes, PeerEvaluator& evaluator, const MethodSpec& method, uint32_t frame, bool applyWood,
               std::vector<float>* out);

private:
    std::vector<std::vector<float>> frames_;  // oldest first
};

}  // namespace canopy::peers
