#include "renderer_figures.h"

#include "bench_common.h"

namespace canopy::bench {

render::RenderSettings vAgainstRayCastSettings(uint32_t width, uint32_t height, uint32_t lightMapSize) {
    render::RenderSettings s;
    s.leafModel = render::LeafModel::Paper;
    s.width = width;
    s.height = height;
    s.lightMapSize = lightMapSize;
    s.terms = render::Terms::Direct;
    return s;
}

test::AovPlanes aovPlanesOf(const render::AovImages& a, uint32_t light, const glm::vec3* centre, float radius) {
    test::AovPlanes p;
    p.width = a.width;
    p.height = a.height;
    for (uint32_t y = 0; y < a.height; ++y)
        for (uint32_t x = 0; x < a.width; ++x) {
            const size_t i = size_t(y) * a.width + x;
            glm::vec4 pc(a.position[4 * i], a.position[4 * i + 1], a.position[4 * i + 2], a.position[4 * i + 3]);
            if (centre && glm::distance(glm::vec3(pc), *centre) > radius) pc.w = 0.f;
            p.positionClass.push_back(pc);
            p.v.push_back(a.v(x, y, light));
        }
    return p;
}

test::AovLight aovLightOf(const render::SceneLight& l) {
    test::AovLight a;
    a.kind = l.kind == canopy::LightType::Spot    ? test::AovLight::Kind::Spot
             : l.kind == canopy::LightType::Point ? test::AovLight::Kind::Point
                                                  : test::AovLight::Kind::Directional;
    a.direction = glm::dvec3(l.direction);
    a.position = glm::dvec3(l.position);
    a.halfAngleDegrees = l.halfAngleDegrees;
    if (l.range) a.range = *l.range;
    return a;
}

scene::Scene embeddedForest(uint32_t trees, uint32_t leaves, uint32_t assets) {
    scene::ProceduralForestParams params;
    params.treeCount = trees;
    params.assets = assets;
    params.tree.leafCount = leaves;
    return scene::makeProceduralForest(params);
}

bool timeFrames(render::SceneRenderer& r, uint32_t frames, FrameTimes* t, std::string* error) {
    render::FrameParams frame;
    return r.frameFromSettings(&frame, error) && timeFrames(r, frame, frames, t, error);
}

bool timeFrames(render::SceneRenderer& r, render::FrameParams frame, uint32_t frames, FrameTimes* t, std::string* error) {
    frame.readBack = false;
    if (!r.renderFrame(frame, nullptr, nullptr, error)) return false;
    frame.timed = true;
    std::vector<double> light, depth, mainPass, total;
    for (uint32_t f = 0; f < frames; ++f) {
        render::FrameTiming timing;
        if (!r.renderFrame(frame, nullptr, &timing, error)) return false;
        light.push_back(timing.lightPassNs * 1e-6);
        depth.push_back(timing.depthPassNs * 1e-6);
        mainPass.push_back(timing.mainPassNs * 1e-6);
        total.push_back(timing.totalNs() * 1e-6);
    }
    t->light.push_back(median(light));
    t->depth.push_back(median(depth));
    t->main.push_back(median(mainPass));
    t->total.push_back(median(total));
    return true;
}

}  // namespace canopy::bench
