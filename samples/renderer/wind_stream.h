// The renderer's wind weights (RenderSettings::wind, docs/wind.md): one canopy_layouts.h WindVertex
// per packed vertex, computed once from the scene by canopy::scene::computeWindWeights and read by
// scene_main.vert through gl_VertexIndex (set 1, binding 4), so the main pass poses every vertex with
// glsl/canopy_wind.glsl as Canopy's light pass does. Without wind: one zero record keeps set 1
// complete. Also the per-frame block both passes read (canopy::wind::frameBlock).
#pragma once

#include <canopy/canopy_layouts.h>
#include <canopy/scene.h>
#include <canopy/scene_wind.h>

#include "device_objects.h"
#include "frame_plan.h"
#include "scene_geometry.h"

namespace canopy::render {

class WindStream {
public:
    WindStream(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
               FeatureReport* report);
    VkDescriptorBufferInfo binding() const { return {buffer_.buffer, 0, VK_WHOLE_SIZE}; }
    // The block of `wind` when the plan poses the tree, else zeros (strength 0: the rest pose).
    layout::WindFrame frameBlock(const WindDesc& wind) const;

private:
    DeviceObjects objects_;
    host::HostBuffer buffer_{};
    bool enabled_ = false;
};

}  // namespace canopy::render
