#version 460
#extension GL_GOOGLE_include_directive : require
// Benchmark-only: the alpha test of an alpha-tested depth-only shadow pass (used only when the
// foliage has masks; without masks the depth pass has no fragment stage at all). No output.
#include "canopy/canopy_layouts.h"

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

void main() {
    if (vMaskLayer != kMaskNone && texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
}
