// The scene renderer's side of glsl/canopy_self_shadow.glsl (RenderSettings::selfShadowMaps,
// constant self_maps = 1: the nearest bucket, 2: the two nearest blended, RenderSettings::selfShadowBlend): the maps' bindings, the instance's slot and object-space light from
// scene_main.vert, and the call scene_main.frag's canopyTransmittanceOf makes for light 0.
#ifndef SCENE_SELF_SHADOW_GLSL
#define SCENE_SELF_SHADOW_GLSL

#include "canopy_self_shadow.glsl"

layout(location = 8) in vec3 inObjectPosition;           // the posed position in the instance's object space
layout(location = 9) flat in vec4 inSelfShadowLight;     // xyz light 0's way in the object frame, w world units per object unit
layout(location = 10) flat in int inSelfShadowSlot;      // FoliageDraw::selfShadowSlot of the instance's asset, -1: none
layout(location = 14) flat in float inLeafGrowth;        // the instance's LOD growth g (scene_main.vert; 1 without LOD)
// Light 0's self-shadow maps (LightCascadesInfo::selfShadowArrayView, and the stencil encodings' counts).
layout(set = 1, binding = 7) uniform sampler2DArray selfShadowMaps;
layout(set = 1, binding = 8) uniform usampler2DArray selfShadowCounts;

// The tree's own leaves in front of the fragment from one bucket's layer: the sample and (the
// stepped model, a leaf) the leaf's depth on that layer's texel ray.
struct SceneSelfShadowBucket {
    CanopyLightSample lightSample;
    vec2 leafDepth;
};

SceneSelfShadowBucket sceneSelfShadowBucket(int slot, vec4 cylinder, vec4 extra, int k, vec2 size, bool isLeaf, vec3 objectFace) {
    mat4 objectToLight;
    const int layer = canopySelfShadowBucketLayer(frame.selfShadow, slot, cylinder, extra, k, size.x, objectToLight);
    SceneSelfShadowBucket b;
    b.lightSample = kStencilCounts != 0 ? canopySelfShadowSampleStencil(selfShadowMaps, selfShadowCounts, extra, layer, objectToLight, inObjectPosition)
                                   : canopySelfShadowSample(selfShadowMaps, extra, layer, objectToLight, inObjectPosition);
    b.leafDepth = kModel == 2 && isLeaf ? canopySelfShadowLeafDepth(extra, objectToLight, size, inObjectPosition, objectFace) : vec2(0.0);
    return b;
}

// The tree's own leaves in front of the fragment: true, with the nearest bucket's sample (or, with
// kSelfMaps = 2, the two buckets bracketing the light and the weight of the second: the caller blends
// their terms) and the world point the other trees' leaves are read at, where its asset has maps and
// their texel is finer than the cascade's at the point (else the cascades alone, as without maps).
// The nearest bucket alone is the light turned by up to pi / K: on canopy_forest_rings' view that
// costs as much MAE as the maps' texels (docs/lod.md "V by distance with LOD").
// ownShare: how much of the shaded leaf the maps hold at the fragment, the weight the stepped model
// takes off the texel's count for the leaf itself. The maps are of the whole tree; a LOD leaf grown
// by g is the kept leaf on 1/g^2 of its area and, elsewhere, a point where the whole tree has no
// leaf (the dropped ones lie beside it): taking a whole leaf off there made LOD's foliage 0.08-0.10
// too light in every ring of canopy_forest_rings (docs/lod.md "V by distance with LOD"). 1/g^2 is 1
// at full detail, so a leaf's light does not jump at the first level.
bool sceneSelfShadow(vec3 worldPos, bool isLeaf, out SceneSelfShadowBucket own, out SceneSelfShadowBucket second, out float secondWeight,
                     out vec3 others, out float ownShare) {
    ownShare = 1.0;
    own.lightSample = canopyCascadeOutside();
    own.leafDepth = vec2(0.0);
    second = own;
    secondWeight = 0.0;
    others = worldPos;
    if (kSelfMaps == 0) return false;
    vec3 objectFace = cross(dFdx(inObjectPosition), dFdy(inObjectPosition));  // before any branch: derivatives
    const vec3 objectLight = inSelfShadowLight.xyz;
    const int slot = inSelfShadowSlot;
    vec4 cylinder, extra;
    canopySelfShadowSlot(frame.selfShadow, slot, cylinder, extra);
    if (!canopySelfShadowApplies(frame.selfShadow, slot, cylinder, extra, inObjectPosition, objectLight)) return false;
    if (!(dot(objectFace, objectFace) > 0.0)) objectFace = -objectLight;
    const vec2 size = vec2(textureSize(selfShadowMaps, 0).xy);
    // Near the camera the cascade's texel may be the finer one: the cascades alone there.
    float blend;
    const int c = canopySelectCascade(sceneLights.lights[0].canopy, worldPos, blend);
    if (c >= 0 && canopyCascadeTexel(sceneLights.lights[0].canopy, c, float(textureSize(lightMaps[0], 0).x)) <=
                      canopySelfShadowTexel(cylinder, inSelfShadowLight.w, size.x))
        return false;
    if (kSelfMaps == 2) {
        int k0, k1;
        canopySelfShadowBucketPair(frame.selfShadow, objectLight, k0, k1, secondWeight);
        own = sceneSelfShadowBucket(slot, cylinder, extra, k0, size, isLeaf, objectFace);
        if (secondWeight > 0.0) second = sceneSelfShadowBucket(slot, cylinder, extra, k1, size, isLeaf, objectFace);
    } else {
        own = sceneSelfShadowBucket(slot, cylinder, extra, canopySelfShadowBucket(frame.selfShadow, objectLight), size, isLeaf, objectFace);
    }
    const float growth = max(inLeafGrowth, 1.0);
    ownShare = 1.0 / (growth * growth);
    others = worldPos + frame.toLight.xyz * (canopySelfShadowFront(cylinder, extra, inObjectPosition, objectLight) * inSelfShadowLight.w);
    return true;
}

#endif
