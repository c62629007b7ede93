#version 460
#extension GL_GOOGLE_include_directive : require
// Opacity shadow maps (Kim & Neumann 2001), the light pass in one raster pass: K slices along the
// light, four per RGBA16F layer of one array image (K = 8: two layers, 16: four), additive blending.
// A fragment adds its optical depth to every slice whose far plane lies behind it (peers.glsl).
// Same vertex stage, alpha test and transparency as Canopy's pass (bench_raster.vert).
#include "canopy/canopy_layouts.h"
#include "peers.glsl"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;
layout(constant_id = 10) const uint kSlices = 8u;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

layout(location = 0) out vec4 outSlices0;
layout(location = 1) out vec4 outSlices1;
layout(location = 2) out vec4 outSlices2;
layout(location = 3) out vec4 outSlices3;

vec4 slicesFrom(uint first, float z, float tau) {
    vec4 v;
    for (uint c = 0u; c < 4u; ++c) {
        const uint k = first + c;
        v[c] = k < kSlices && z <= float(k + 1u) / float(kSlices) ? tau : 0.0;
    }
    return v;
}

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    const float z = gl_FragCoord.z;
    const float tau = peerOpticalDepth(vOpacity);
    outSlices0 = slicesFrom(0u, z, tau);
    outSlices1 = slicesFrom(4u, z, tau);
    if (kSlices > 8u) {
        outSlices2 = slicesFrom(8u, z, tau);
        outSlices3 = slicesFrom(12u, z, tau);
    }
}
