#version 460
#extension GL_GOOGLE_include_directive : require
// Light-space pass (paper sect. 3.2-3.3), vertex stage: world -> light clip space with the
// orthographic, texel-snapped matrix fitted on the CPU. Everything a fragment needs that is constant
// per leaf travels flat, so the fragment stage does no interpolation work for it.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;
// false when every leaf is opaque (docs/features.md): each leaf then weighs exactly 1 = 1 - 0, the
// opacity attribute is not fetched (the pipeline does not even bind it) and the count is a plain count.
layout(constant_id = kSpecCountWeighting) const bool kCountWeighting = true;

layout(location = 0) in vec3 inPosition;    // kAttrPosition
layout(location = 1) in vec2 inTexcoord;    // kAttrTexcoord
layout(location = 3) in uint inMaskLayer;   // kAttrMaskLayer
layout(location = 4) in float inOpacity;    // kAttrOpacity: 1 - leaf transparency

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat out float vOpacity;
layout(location = 1) out vec2 vTexcoord;
layout(location = 2) flat out uint vMaskLayer;

void main() {
    gl_Position = pc.worldToLight * vec4(inPosition, 1.0);
    vOpacity = kCountWeighting ? inOpacity : 1.0;
    // Without masks the two outputs are constants the compiler folds away.
    vTexcoord = kUseAlphaMask ? inTexcoord : vec2(0.0);
    vMaskLayer = kUseAlphaMask ? inMaskLayer : kMaskNone;
}
