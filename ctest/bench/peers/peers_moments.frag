#version 460
#extension GL_GOOGLE_include_directive : require
// Moment shadow maps for translucent occluders (Peters et al. 2016), four power moments: each
// fragment adds its optical depth tau times (z, z^2, z^3, z^4) into an RGBA32F target and tau (the
// zeroth moment) into an R32F target, additive blending (peers.glsl). 32-bit moments, not quantised.
#include "canopy/canopy_layouts.h"
#include "peers.glsl"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

layout(location = 0) out vec4 outMoments;
layout(location = 1) out float outZeroth;

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    const float tau = peerOpticalDepth(vOpacity);
    outMoments = peerMomentsOf(gl_FragCoord.z, tau);
    outZeroth = tau;
}
