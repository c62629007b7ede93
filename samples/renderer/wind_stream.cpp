#include "wind_stream.h"

#include <canopy/wind.h>

#include <cstring>

namespace canopy::render {

WindStream::WindStream(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
                       FeatureReport* report)
    : objects_(host), enabled_(plan.wind) {
    const size_t records = plan.wind ? packed.vertices.size() : 1;
    buffer_ = objects_.buffer(records * sizeof(layout::WindVertex), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    auto* out = static_cast<layout::WindVertex*>(buffer_.mapped);
    std::memset(out, 0, records * sizeof(layout::WindVertex));
    if (plan.wind) {
        const scene::SceneWind wind = scene::computeWindWeights(scene);
        for (const Draw& d : packed.draws) {
            const std::vector<layout::WindVertex>& w = wind.primitives[d.primitive];
            std::memcpy(out + d.vertexOffset, w.data(), w.size() * sizeof(layout::WindVertex));
        }
    }
    report->resources.push_back({plan.wind ? "renderer.wind_vertices" : "renderer.wind_vertices (1 zero record)",
                                 deviceBytes(objects_.device(), buffer_)});
}

layout::WindFrame WindStream::frameBlock(const WindDesc& wind) const {
    return enabled_ ? wind::frameBlock(wind) : layout::WindFrame{};
}

}  // namespace canopy::render
