#version 460
#extension GL_GOOGLE_include_directive : require
// A far tree's impostor texel, shaded with Canopy's terms (docs/lod.md, "The far tier"): the baked
// ambient as the full tree's leaves showed it from this view (Eq. 3, front or back side as seen), plus
// Eq. 6 of light 0 with the texel's own normal and the V the full tree's leaves had under the nearest
// light bucket (its own light map: the crown's density and depths, not the cascades') and the crown's
// scattered sun they had under it beyond V (the physical leaf). The depth is the
// texel's own surface point, so trunks and other trees meet it as they would meet the leaves.
#include "impostor_common.glsl"
#include "impostor_interface.glsl"
#include "canopy_lighting.glsl"

// 0: the quad's own depth (impostor_main.vert), no gl_FragDepth, so the early depth test can drop the
// texels nearer trees hide (impostor_stage.h: the impostors alone, drawn front to back).
layout(constant_id = 8) const int kTexelDepth = 1;

layout(location = 0) in vec2 inUv;
layout(location = 1) flat in int inView;
layout(location = 2) flat in int inBucket;
layout(location = 3) flat in float inFade;
layout(location = 4) flat in vec4 inRow0;
layout(location = 5) flat in vec4 inRow1;
layout(location = 6) flat in vec4 inRow2;
layout(location = 7) flat in vec3 inNormalColumn0;
layout(location = 8) flat in vec3 inNormalColumn1;
layout(location = 9) flat in vec3 inNormalColumn2;

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outAovPosition;
layout(location = 2) out vec4 outAovNormal;
layout(location = 3) out vec4 outAovVisibility;
layout(location = 4) out vec4 outAovVisibility4;

// Bucket texel `index`'s scattered sun, per unit albedo and light colour: the words after the V halves,
// one shared-exponent word each (9-bit mantissas r, g, b from bit 0, 5-bit exponent biased by 15 + 9).
vec3 impostorScatteredSun(int totalTexels, int index) {
    const uint w = atlas.words[6 * totalTexels + (kBuckets * totalTexels + 1) / 2 + index];
    return vec3(uvec3(w, w >> 9, w >> 18) & uvec3(511u)) * exp2(float(w >> 27) - 24.0);
}

void main() {
    // The blend band: the leaves keep the pixels whose threshold is at or above the fade.
    if (!(impostorDither(gl_FragCoord.xy) < inFade)) discard;
    const ivec2 texel = clamp(ivec2(inUv * float(kCell)), ivec2(0), ivec2(kCell - 1));
    const int cellTexels = kCell * kCell;
    const int t = inView * cellTexels + texel.y * kCell + texel.x;
    const uint w0 = atlas.words[6 * t], w1 = atlas.words[6 * t + 1];
    const vec2 zc = unpackHalf2x16(w1);
    if (!(zc.y > 0.5)) discard;
    const vec4 p = vec4(unpackHalf2x16(w0), zc.x, 1.0);
    const vec3 world = vec3(dot(inRow0, p), dot(inRow1, p), dot(inRow2, p));
    const vec4 clip = push.viewProj * vec4(world, 1.0);
    if (kTexelDepth != 0) gl_FragDepth = clamp(clip.z / clip.w, 0.0, 1.0);
    const vec3 objectNormal = impostorOctDecode(unpackSnorm2x16(atlas.words[6 * t + 2]));
    const vec3 nWorld = mat3(inNormalColumn0, inNormalColumn1, inNormalColumn2) * objectNormal;
    vec3 n = dot(nWorld, nWorld) > 1e-30 ? normalize(nWorld) : objectNormal;
    // The atlas holds the normal turned to the bake camera of this view; a two-sided leaf is shaded
    // with the side the eye sees, which a view up to half a step away may see from the other side.
    if (dot(n, push.cameraPosition.xyz - world) < 0.0) n = -n;
    const vec2 ar = unpackHalf2x16(atlas.words[6 * t + 3]);
    const vec2 ba = unpackHalf2x16(atlas.words[6 * t + 4]);
    const vec2 gb = unpackHalf2x16(atlas.words[6 * t + 5]);
    const vec3 albedo = vec3(ar, ba.x), ambient = vec3(ba.y, gb);
    const int totalTexels = kAzimuths * kElevations * cellTexels;
    const int vIndex = inBucket * totalTexels + t;
    const vec2 vPair = unpackHalf2x16(atlas.words[6 * totalTexels + vIndex / 2]);
    const float v = (vIndex % 2) == 0 ? vPair.x : vPair.y;
    vec3 color = vec3(0.0);
    if (kTerms == 0) color = albedo;
    if (kTerms == 1 || kTerms == 3) color += ambient;
    if (kTerms == 2 || kTerms == 3) {
        const vec3 l = normalize(push.toLight.xyz);
        // The leaf model of the leaves it replaces: the physical leaf's unlit side transmits T = t C
        // (canopyLeafDirect), the paper's Eq. 6 its e^{-s_i} e^{-s_o} on both sides.
        const vec3 transmission = vec3(unpackHalf2x16(floatBitsToUint(push.toLight.w)), unpackHalf2x16(floatBitsToUint(push.cameraPosition.w)).x);
        // The physical leaf also gets the crown's scattered sun the leaves had under this bucket
        // (crown_scatter, crown_neighbours; 0 when they are off): baked beside V, as they showed it.
        const vec3 direct = kLeafModel == 1 ? canopyLeafDirect(v, n, l, transmission) + impostorScatteredSun(totalTexels, vIndex)
                                            : vec3(canopyEq6K(v, n, l, push.toLight.w));
        color += albedo * push.lightColor.rgb * direct;
    }
    outColor = vec4(color, 1.0);
    if (kAovs != 0) {
        outAovPosition = vec4(world, 1.0);  // class 1: foliage
        outAovNormal = vec4(n, 0.0);
        outAovVisibility = vec4(v, 1.0, 1.0, 1.0);
        if (kAovVisibilityAttachments > 1) outAovVisibility4 = vec4(1.0);
    }
}
