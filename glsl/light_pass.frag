#version 460
#extension GL_GOOGLE_include_directive : require
// Light-space pass, fragment stage. One colour target (RGBA32F by default; LightMapEncoding), no
// depth test: the blend unit does the
// work (colour op MIN on (z, 1 - z, z) -> R = Zn, G = 1 - Zf, B masked off by the write mask; alpha op ADD on the leaf opacity ->
// A = opacity-weighted count). Kept minimal on purpose: the pass is benchmarked against a plain
// depth-only alpha-tested shadow pass. kUseAlphaMask = false compiles the mask fetch out.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;
// false (every leaf opaque): each leaf weighs exactly 1, so the fragment stage reads no input at all
// and the rasteriser sets up no interpolant for it.
layout(constant_id = kSpecCountWeighting) const bool kCountWeighting = true;

layout(constant_id = kSpecLightMapInitDraw) const bool kInitDraw = false;
// LightMapEncoding (canopy_layouts.h): Rgba16Unorm stores the count / kLightMapUnormCountRange; the
// other encodings store it as it is (Rg32fStencil has no A: the stencil counts).
layout(constant_id = kSpecLightMapEncoding) const uint kEncoding = kLightMapRgba32f;

// Spot and point lights store the linear distance from the light normalised to [near, range]
// (canopy.h "Lights"), and leaf parts outside that range are not in the map.
layout(constant_id = kSpecLightType) const uint kLightType = kLightDirectional;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;
layout(location = 3) in vec3 vFromLight;

layout(location = 0) out vec4 outLightMap;

void main() {
    if (kInitDraw) {
        outLightMap = vec4(1.0, 1.0, 1.0, 0.0);  // the empty texel (canopy_layouts.h)
        return;
    }
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    float z = gl_FragCoord.z;
    if (kLightType != kLightDirectional) {
        z = (length(vFromLight) - pc.maskCutoff.w) * pc.localLight.w;
        if (!(z >= 0.0 && z <= 1.0)) discard;
    }
    // Opaque meshes: each leaf weighs the draw's count weight scale (1 without level of detail).
    const float weight = kCountWeighting ? vOpacity : pc.maskCutoff.y;
    outLightMap = vec4(z, 1.0 - z, z, kEncoding == kLightMapRgba16Unorm ? weight * (1.0 / kLightMapUnormCountRange) : weight);
}
