// Timing whole frames of the sample renderer, shared by canopy_bench_frame and canopy_forest_figures:
// one repetition is an untimed frame (the JIT, the uploads), then `frames` timed ones whose medians
// per pass go into the repetition's lists. The tools pair the repetitions of their configurations
// (bench::medianOfPairedRatios).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bench_common.h"
#include "scene_renderer.h"

namespace canopy::bench {

// Medians of the timed frames, one entry per repetition, in milliseconds.
struct FrameTimes {
    std::vector<double> light, depth, main, total;
};

inline bool timeRepetition(render::SceneRenderer& renderer, uint32_t frames, FrameTimes* times, std::string* error) {
    render::FrameParams frame;
    if (!renderer.frameFromSettings(&frame, error)) return false;
    frame.readBack = false;
    if (!renderer.renderFrame(frame, nullptr, nullptr, error)) return false;
    frame.timed = true;
    std::vector<double> light, depth, mainPass, total;
    for (uint32_t f = 0; f < frames; ++f) {
        render::FrameTiming t;
        if (!renderer.renderFrame(frame, nullptr, &t, error)) return false;
        light.push_back(t.lightPassNs * 1e-6);
        depth.push_back(t.depthPassNs * 1e-6);
        mainPass.push_back(t.mainPassNs * 1e-6);
        total.push_back(t.totalNs() * 1e-6);
    }
    times->light.push_back(median(light));
    times->depth.push_back(median(depth));
    times->main.push_back(median(mainPass));
    times->total.push_back(median(total));
    return true;
}

}  // namespace canopy::bench
