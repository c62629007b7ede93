#version 460
#extension GL_GOOGLE_include_directive : require
// The scene renderer's shading.
//  Baseline: Lambert (two-sided for leaves) x depth shadow map + constant ambient.
//  Canopy:   leaves  L_o = A + albedo * light * f_r, with f_r = Eq. 6 of L_i = Eq. 4 (or the
//            transmittance or stepped variant) and A = albedo * baked ambient (Eq. 3, front/back) when the
//            scene has it, else albedo * constant ambient (Eq. 2);
//            receivers (ground, trunk) Lambert x light-map visibility (sect. 3.3);
//            the trunk's own shadow comes from the depth shadow map (occluders only) when the host
//            rendered it (frame.options.w = 1), else receivers get the light map's term alone.
//  Baked ambient already holds the leaf's base colour factor (C of Eq. 3): it is modulated by the
//  base colour texture only, so the factor is not applied twice.
#include "scene_common.glsl"
#include "scene_frame.glsl"
#include "canopy_lighting.glsl"
#include "canopy_cascades.glsl"

// The frame's variant, fixed per pipeline (specialization constants, not shader copies): the
// compiler drops the branches a frame never takes, which on a SIMD CPU rasteriser (lavapipe) would
// otherwise all be executed under lane masks. The same values are in FrameUniforms for reference.
layout(constant_id = 0) const int kLighting = 0;      // 0 baseline, 1 Canopy
layout(constant_id = 1) const int kTerms = 3;         // 0 none, 1 ambient, 2 direct, 3 complete
layout(constant_id = 2) const int kModel = 1;         // 0 paper Eq. 4, 1 transmittance, 2 stepped
layout(constant_id = 3) const int kDepthMap = 1;      // 1 = the depth shadow map was rendered
layout(constant_id = 4) const int kPcf = 1;           // 1 = 3x3 PCF, 0 = one tap
layout(constant_id = 5) const int kBakedAmbient = 0;  // 1 = per-vertex baked ambient (Eq. 3)
// Which surfaces this pipeline draws (docs/features.md): 0 = any (the class is read per draw),
// 1 = leaves only, 2 = receivers/occluders only. A scene without receivers gets no pipeline with
// the receiver path at all; a leaf-only pipeline carries no receiver code and vice versa.
layout(constant_id = 6) const int kSurface = 0;
// 1 = also write the per-pixel AOVs (samples/renderer/shader_interface.h, kAovLocation*): world
// position + class, world shading normal, and V, the transmittance applied to the direct light.
layout(constant_id = 7) const int kAovs = 0;
// Light-map and depth-map cascades (FramePlan::cascades): 1 = one map fitted to the scene, read with
// one fetch and no cascade choice (a lane-masked SIMD rasteriser runs every path it is given).
layout(constant_id = 8) const int kCascades = 1;
// 1 = some draw of the scene has a tangent-space normal map (draw.surface.y says which); 0 = no
// normal-map code at all.
layout(constant_id = 10) const int kNormalMaps = 0;

// Per-draw constants come from the CPU (include/canopy/lighting.h): draw.leaf.z =
// leafLogOverOpacity(alpha), draw.leaf.w = leafTransmittedFraction(s_i, s_o); frame.ambientColor.w =
// leafLogOverOpacity(scene alpha) for receivers. A CPU rasteriser would otherwise evaluate the
// uniform log/exp once per fragment.

layout(location = 0) in vec3 inWorldPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inTexcoord;
layout(location = 3) in vec3 inAmbientFront;
layout(location = 4) in vec3 inAmbientBack;
layout(location = 5) in vec4 inTangent;         // xyz world tangent, w handedness (kNormalMaps)
layout(location = 6) in vec2 inNormalTexcoord;  // the normal map's uvs (kNormalMaps)

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outAovPosition;    // xyz world position, w class (1 foliage, 2 occluder, 3 receiver)
layout(location = 2) out vec4 outAovNormal;      // xyz world shading normal
layout(location = 3) out vec4 outAovVisibility;  // x: V of light 0 (y, z, w: lights 1-3 when there are more)

// The glTF tangent-space normal: n = normalize(T x + B y + N z) with (x, y, z) = (2 texel - 1) scaled
// by (scale, scale, 1), B = cross(N, T) * handedness, T made orthogonal to the interpolated N.
vec3 normalMapped(vec3 geometricNormal) {
    if (kNormalMaps == 0 || draw.surface.y < 0.5) return geometricNormal;
    vec3 t = inTangent.xyz - geometricNormal * dot(geometricNormal, inTangent.xyz);
    if (!(dot(t, t) > 1e-12)) return geometricNormal;
    t = normalize(t);
    vec3 b = cross(geometricNormal, t) * (inTangent.w < 0.0 ? -1.0 : 1.0);
    vec3 m = texture(normalMap, inNormalTexcoord).xyz * 2.0 - 1.0;
    m.xy *= draw.surface.x;
    vec3 n = t * m.x + b * m.y + geometricNormal * m.z;
    return dot(n, n) > 1e-12 ? normalize(n) : geometricNormal;
}

// 1 = lit, 0 = in shadow. Points outside the map's footprint or depth range are lit. With
// cascades: the first layer whose window, less its margin, holds the point (none: lit); the loop
// has a constant bound and constant indices (no divergence, no indexed uniform reads).
float shadowFactor(vec3 worldPosition, vec3 normalTowardsLight) {
    int chosen = -1;
    vec4 params = vec4(0.0), clip = vec4(0.0, 0.0, 0.0, 1.0);
    for (int c = kCascades - 1; c >= 0; --c) {
        const vec4 p = frame.shadowViewProj[c] * vec4(worldPosition + normalTowardsLight * frame.shadowParams[c].x, 1.0);
        // One layer: its whole window (tested below); cascades: the first whose window less its margin holds it.
        if (kCascades == 1 || (c < int(frame.cameraPosition.w) && max(abs(p.x), abs(p.y)) <= 1.0 - frame.shadowParams[c].w)) {
            chosen = c;
            params = frame.shadowParams[c];
            clip = p;
        }
    }
    if (chosen < 0) return 1.0;
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    float depth = ndc.z - params.y;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || depth > 1.0) return 1.0;
    if (kPcf == 0) return texture(shadowMap, vec4(uv, float(chosen), depth));
    float sum = 0.0;
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
            sum += texture(shadowMap, vec4(uv + vec2(x, y) * params.z, float(chosen), depth));
    return sum / 9.0;
}

// Canopy's light map at a point: the cascade's sample and the next one's with the blend weight
// (canopy_cascades.glsl). One cascade (a single tree's fitted map): its texel, no window margin, as
// canopyFetchLightMap reads a single map.
int lightMapSamples(vec3 worldPosition, out CanopyLightSample first, out CanopyLightSample next, out float blend) {
    if (kCascades == 1) {
        first = canopyFetchCascade(lightMap, lightCascades.worldToLight[0], 0, worldPosition);
        next = first;
        blend = 0.0;
        return 0;
    }
    return canopyCascadeSamples(lightMap, lightCascades, worldPosition, first, next, blend);
}

// L_i of a leaf (before the occluders' shadow) from its sample on layer `layer` (-1: outside every
// cascade): Eq. 4 clamped, the transmittance model, or the stepped model.
float leafLight(CanopyLightSample s, int layer, vec3 faceNormal) {
    const float alpha = draw.leaf.x;
    // Eq. 4 as printed grows with the count; used as the light factor L_i it is clamped to
    // [0, 1] (a darkening factor, as the paper describes it).
    if (kModel == 0) return clamp(canopyEq4(s, alpha), 0.0, 1.0);
    if (kModel == 2) {
        if (layer < 0) return 1.0;
        // The leaf's own plane extrapolated to the texel centre of the layer it is read from.
        // Layer `layer`'s matrix picked with constant indices (as the cascade choice): no indexed
        // uniform read, which a lane-masked SIMD rasteriser turns into a gather per lane.
        mat4 worldToLight = lightCascades.worldToLight[0];
        for (int k = 1; k < kCascades; ++k)
            if (k == layer) worldToLight = lightCascades.worldToLight[k];
        const vec2 leafDepth =
            canopyLeafDepthAtTexelCentreOfSize(vec2(textureSize(lightMap, 0).xy), worldToLight, inWorldPosition, faceNormal) +
            vec2(0.0, canopyLightMapDepthTolerance(canopyCascadeEncoding(lightCascades)));
        // The leaves in front are represented by the scene's mean transparency (the receivers' constants).
        return canopyLeafTransmittanceSteppedK(s, leafDepth, 1.0 - alpha, 1.0 - frame.canopy.z, frame.ambientColor.w);
    }
    return canopyIsEmpty(s) ? 1.0
                            : canopyTransmittanceK(s.count, canopyDepthFraction(s.zFragment, s.zNear, s.zFar), draw.leaf.z);
}

// The receivers' visibility (sect. 3.3).
float receiverLight(CanopyLightSample s) {
    if (kModel == 2) return canopyReceiverVisibilitySteppedK(s, 1.0 - frame.canopy.z, frame.ambientColor.w);
    return canopyIsEmpty(s) ? 1.0
                            : canopyTransmittanceK(s.count, canopyReceiverFraction(s.zFragment, s.zNear, s.zFar),
                                                   frame.ambientColor.w);
}

void main() {
    vec4 textureColor = draw.params.z > 0.5 ? texture(baseColorTexture, inTexcoord) : vec4(1.0);
    vec4 albedo = draw.baseColor * textureColor;
    if (alphaRejected(albedo.a)) discard;

    vec3 geometricNormal = normalize(inNormal);
    vec3 toCamera = normalize(frame.cameraPosition.xyz - inWorldPosition);
    bool frontSideSeen = dot(geometricNormal, toCamera) >= 0.0;
    vec3 n = normalMapped(geometricNormal);
    // Two-sided surfaces (leaves) are shaded with the normal of the side the camera sees (the whole
    // tangent frame turns with it, as glTF's back faces do).
    if (draw.params.w > 0.5 && !frontSideSeen) n = -n;
    vec3 l = frame.toLight.xyz;
    float nDotL = max(dot(n, l), 0.0);

    const int terms = kTerms;
    const bool wantAmbient = terms == 1 || terms == 3;
    const bool wantDirect = terms == 2 || terms == 3;
    vec3 color = vec3(0.0);
    // The transmittance applied to the direct light (the AOV's V): 1 where nothing attenuates it.
    float directVisibility = 1.0;
    if (terms == 0) {
        color = albedo.rgb;
    } else if (kLighting == 0) {
        if (wantAmbient) color += albedo.rgb * frame.ambientColor.rgb;
        // The AOV wants the shadow map's visibility also where the surface faces away from the light.
        if (wantDirect && (nDotL > 0.0 || kAovs != 0)) directVisibility = shadowFactor(inWorldPosition, n);
        if (wantDirect && nDotL > 0.0) color += albedo.rgb * frame.lightColor.rgb * nDotL * directVisibility;
    } else {
        bool isLeaf = kSurface == 1 ? true : kSurface == 2 ? false : abs(draw.params.y - kClassFoliage) < 0.5;
        // Ambient-only frames read no light map at all.
        CanopyLightSample s, sNext;
        s.inside = false;
        sNext.inside = false;
        float blend = 0.0;
        float occluderShadow = 1.0;
        int layer = -1;
        // The stepped model's leaf plane: the face normal from the position derivatives (not the
        // shading normal), taken here in uniform control flow.
        vec3 faceNormal = geometricNormal;
        if (kModel == 2) {
            faceNormal = cross(dFdx(inWorldPosition), dFdy(inWorldPosition));
            faceNormal = dot(faceNormal, faceNormal) > 0.0 ? faceNormal : geometricNormal;
        }
        if (wantDirect) {
            layer = lightMapSamples(inWorldPosition, s, sNext, blend);
            vec3 n2l = dot(geometricNormal, l) >= 0.0 ? geometricNormal : -geometricNormal;
            if (kDepthMap != 0) occluderShadow = shadowFactor(inWorldPosition, n2l);
        }
        if (isLeaf) {
            float li = leafLight(s, layer, faceNormal);
            if (kCascades > 1 && blend > 0.0) li = mix(li, leafLight(sNext, layer + 1, faceNormal), blend);
            li *= occluderShadow;
            if (wantDirect) directVisibility = li;
            // s_o: the outgoing distance, taken equal to the leaf thickness (deterministic): draw.leaf.w
            // is e^{-s_i} e^{-s_o} (canopyEq6's transmitted part).
            float direct = canopyEq6K(li, n, l, draw.leaf.w);
            if (wantAmbient)
                color += kBakedAmbient != 0 ? textureColor.rgb * (frontSideSeen ? inAmbientFront : inAmbientBack)
                                              : albedo.rgb * frame.ambientColor.rgb;
            if (wantDirect) color += albedo.rgb * frame.lightColor.rgb * direct;
        } else {
            float visibility = receiverLight(s);
            if (kCascades > 1 && blend > 0.0) visibility = mix(visibility, receiverLight(sNext), blend);
            visibility *= occluderShadow;
            if (wantDirect) directVisibility = visibility;
            if (wantAmbient) color += albedo.rgb * frame.ambientColor.rgb;
            if (wantDirect) color += albedo.rgb * frame.lightColor.rgb * nDotL * visibility;
        }
    }
    outColor = vec4(color, 1.0);
    if (kAovs != 0) {
        outAovPosition = vec4(inWorldPosition, draw.params.y + 1.0);  // class: 1 foliage, 2 occluder, 3 receiver
        outAovNormal = vec4(n, 0.0);
        outAovVisibility = vec4(directVisibility, 1.0, 1.0, 1.0);
    }
}
