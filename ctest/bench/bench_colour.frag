#version 460
#extension GL_GOOGLE_include_directive : require
// Benchmark-only: the fragment stage of glsl/light_pass.frag, for the host-side variants of the
// light pass (other formats, no blending, position-only input). Same output, same mask test.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

layout(location = 0) out vec4 outLightMap;
layout(location = 1) out vec4 outCount;  // the count split into a second target (variant only)

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    const float z = gl_FragCoord.z;
    outLightMap = vec4(z, 1.0 - z, z, vOpacity);
    outCount = vec4(vOpacity);
}
