#version 460
#extension GL_GOOGLE_include_directive : require
// The scene renderer's shading.
//  Baseline: Lambert (two-sided for leaves) x depth shadow map + constant ambient.
//  Canopy:   leaves  L_o = A + albedo * light * f_r, with f_r = Eq. 6 of L_i = Eq. 4 (or the
//            transmittance variant) and A = albedo * baked ambient (Eq. 3, front/back) when the
//            scene has it, else albedo * constant ambient (Eq. 2);
//            receivers (ground, trunk) Lambert x light-map visibility (sect. 3.3);
//            the trunk's own shadow still comes from the depth shadow map (occluders only).
#include "scene_common.glsl"
#include "scene_frame.glsl"
#include "canopy_lighting.glsl"

layout(location = 0) in vec3 inWorldPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inTexcoord;
layout(location = 3) in vec3 inAmbientFront;
layout(location = 4) in vec3 inAmbientBack;

layout(location = 0) out vec4 outColor;

// 1 = lit, 0 = in shadow. Points outside the map's footprint or depth range are lit.
float shadowFactor(vec3 worldPosition, vec3 normalTowardsLight) {
    vec4 clip = frame.lightViewProj * vec4(worldPosition + normalTowardsLight * frame.toLight.w, 1.0);
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    float depth = ndc.z - frame.lightColor.w;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || depth > 1.0) return 1.0;
    if (frame.options.x < 0.5) return texture(shadowMap, vec3(uv, depth));
    float sum = 0.0;
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
            sum += texture(shadowMap, vec3(uv + vec2(x, y) * frame.options.z, depth));
    return sum / 9.0;
}

void main() {
    vec4 albedo = materialColor(inTexcoord);
    if (alphaRejected(albedo.a)) discard;

    vec3 geometricNormal = normalize(inNormal);
    vec3 toCamera = normalize(frame.cameraPosition.xyz - inWorldPosition);
    bool frontSideSeen = dot(geometricNormal, toCamera) >= 0.0;
    vec3 n = geometricNormal;
    // Two-sided surfaces (leaves) are shaded with the normal of the side the camera sees.
    if (draw.params.w > 0.5 && !frontSideSeen) n = -n;
    vec3 l = frame.toLight.xyz;
    float nDotL = max(dot(n, l), 0.0);

    int terms = int(frame.options.y + 0.5);
    bool wantAmbient = terms == 1 || terms == 3;
    bool wantDirect = terms == 2 || terms == 3;
    vec3 color = vec3(0.0);
    if (terms == 0) {
        color = albedo.rgb;
    } else if (frame.canopy.x < 0.5) {
        if (wantAmbient) color += albedo.rgb * frame.ambientColor.rgb;
        if (wantDirect && nDotL > 0.0)
            color += albedo.rgb * frame.lightColor.rgb * nDotL * shadowFactor(inWorldPosition, n);
    } else {
        CanopyLightSample s = canopyFetchLightMap(lightMap, frame.worldToLight, inWorldPosition);
        bool isLeaf = abs(draw.params.y - kClassFoliage) < 0.5;
        vec3 n2l = dot(geometricNormal, l) >= 0.0 ? geometricNormal : -geometricNormal;
        float occluderShadow = shadowFactor(inWorldPosition, n2l);
        if (isLeaf) {
            float alpha = draw.leaf.x;
            // Eq. 4 as printed grows with the count; used as the light factor L_i it is clamped to
            // [0, 1] (a darkening factor, as the paper describes it).
            float li = frame.canopy.y < 0.5 ? clamp(canopyEq4(s, alpha), 0.0, 1.0) : canopyLeafTransmittance(s, alpha);
            li *= occluderShadow;
            // s_o: the outgoing distance, taken equal to the leaf thickness (deterministic).
            float direct = canopyEq6(li, n, l, draw.leaf.y, draw.leaf.y);
            vec3 ambient = frame.canopy.w > 0.5 ? (frontSideSeen ? inAmbientFront : inAmbientBack) : frame.ambientColor.rgb;
            if (wantAmbient) color += albedo.rgb * ambient;
            if (wantDirect) color += albedo.rgb * frame.lightColor.rgb * direct;
        } else {
            float visibility = canopyReceiverVisibility(s, frame.canopy.z) * occluderShadow;
            if (wantAmbient) color += albedo.rgb * frame.ambientColor.rgb;
            if (wantDirect) color += albedo.rgb * frame.lightColor.rgb * nDotL * visibility;
        }
    }
    outColor = vec4(color, 1.0);
}
