// The per-frame re-bake of a tree in the wind (docs/wind.md, `canopy animate --rebake-per-frame N`):
// one canopy::Bake over the host's own buffers (BakeDesc::source = HostBuffers), created once at a
// low resolution N, and at every pose the host writes the posed vertices (the CPU twin of
// glsl/canopy_wind.glsl) into those buffers, records the barrier canopy.h states and the bake, and
// runs Eq. 3 on the counts (scene::ambientFromCounts). Nothing is re-created per frame and Canopy
// copies nothing. The six views frame the rest bounds grown by the wind's reach at its peak
// strength, so the framing (and the texel area of Eq. 3) is the same at every pose.
#pragma once

#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/scene.h>
#include <canopy/scene_bake.h>
#include <canopy/scene_wind.h>

#include <memory>
#include <string>

#include "vulkan_host.h"

namespace canopy::render {

struct PoseBakeTiming {
    double poseMs = 0, gpuRasterMs = 0, gpuCountMs = 0, eq3Ms = 0, wallMs = 0;  // this pose: CPU pose + write, GPU, Eq. 3, all
};

class PoseBaker {
public:
    // `rest`: the scene at rest (foliage + occluders); `peak`: the wind at its strongest that will be
    // baked (wind::peakStrength frames the views). Null with *error naming the problem.
    static std::unique_ptr<PoseBaker> create(host::VulkanHost& host, const scene::Scene& rest, const scene::SceneBakeSettings& settings,
                                             const WindDesc& peak, std::string* error);
    ~PoseBaker();
    PoseBaker(const PoseBaker&) = delete;
    PoseBaker& operator=(const PoseBaker&) = delete;

    // Bakes the pose of `wind`: `posed` becomes the rest scene posed (poseScene) with its baked
    // ambient written per vertex. False with *error on failure.
    bool bake(const WindDesc& wind, scene::Scene* posed, scene::SceneBakeResult* result, PoseBakeTiming* timing, std::string* error);

private:
    explicit PoseBaker(host::VulkanHost& host) : host_(host) {}
    bool createBuffers(const WindDesc& peak, std::string* error);
    host::VulkanHost& host_;
    scene::Scene rest_;
    scene::SceneWind weights_;
    scene::SceneBakeSettings settings_;
    scene::CanopyGeometry geometry_;
    std::string messages_;
    Context* context_ = nullptr;
    Bake* bake_ = nullptr;
    host::HostBuffer vertices_{}, indices_{}, staging_{};
    BakeDesc desc_{};
};

}  // namespace canopy::render
