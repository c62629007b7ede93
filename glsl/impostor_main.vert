#version 460
#extension GL_GOOGLE_include_directive : require
// A far tree as one quad (samples/renderer/impostor_stage.h): the quad of the atlas view nearest to
// the direction the eye sees the tree from (in the tree's own frame, so the instance's yaw picks the
// view), spanning the crown's bounding sphere, mapped to the world by the instance's rows. The view
// and the light bucket are chosen here, once per vertex, and passed flat.
#include "impostor_common.glsl"
#include "impostor_interface.glsl"

// Per view of the atlas: the rectangle of its cell the crown covers, (u0, v0, u1, v1), v down
// (impostor_stage.cpp): the quad spans it alone, not the bounding sphere's whole square.
layout(std430, set = 0, binding = 2) readonly buffer ImpostorRects { vec4 rects[]; } viewRects;
// 1: the fragment stage writes each texel's own depth; 0: the quad is at one depth, that of the point
// half the crown's radius in front of its centre (about where the crown's near side is), so that the
// fragment stage need not write it (impostor_stage.h).
layout(constant_id = 8) const int kTexelDepth = 1;

layout(location = 0) out vec2 outUv;             // (0, 0) top left of the view's cell
layout(location = 1) flat out int outView;
layout(location = 2) flat out int outBucket;
layout(location = 3) flat out float outFade;
layout(location = 4) flat out vec4 outRow0;
layout(location = 5) flat out vec4 outRow1;
layout(location = 6) flat out vec4 outRow2;
// The normal matrix of the turned instance (inverse transpose of its linear part), by columns: made
// once per vertex here, not per fragment.
layout(location = 7) flat out vec3 outNormalColumn0;
layout(location = 8) flat out vec3 outNormalColumn1;
layout(location = 9) flat out vec3 outNormalColumn2;

// The rotation taking unit vector a to unit vector b (Rodrigues); the identity for a = b.
mat3 rotationBetween(vec3 a, vec3 b) {
    const vec3 k = cross(a, b);
    const float sine2 = dot(k, k), cosine = dot(a, b);
    if (!(sine2 > 1e-12)) return mat3(1.0);
    const mat3 skew = mat3(0.0, k.z, -k.y, -k.z, 0.0, k.x, k.y, -k.x, 0.0);
    return mat3(1.0) + skew + skew * skew * ((1.0 - cosine) / sine2);
}

void main() {
    const int base = 4 * gl_InstanceIndex;
    const vec4 r0 = instances.records[base], r1 = instances.records[base + 1], r2 = instances.records[base + 2];
    const mat3 linear = transpose(mat3(r0.xyz, r1.xyz, r2.xyz));
    const vec3 translation = vec3(r0.w, r1.w, r2.w);
    const vec3 center = push.asset.xyz;
    const vec3 eyeInObject = inverse(linear) * (push.cameraPosition.xyz - translation);
    const vec3 toEye = normalize(eyeInObject - center);
    const int view = impostorNearestView(toEye, kAzimuths, kElevations);
    const vec3 viewDirection = impostorViewDirection(view, kAzimuths, kElevations);
    // The view turned about the crown's centre to face the eye exactly: a camera-facing quad, whose
    // texels show the crown's side toward the eye (the side a leaf's normal faces) rather than the
    // view's, up to half a view step away. Folded into the instance: object' = centre + Q (object - centre).
    const mat3 q = rotationBetween(viewDirection, toEye);
    const mat3 turned = linear * q;
    const vec3 turnedTranslation = linear * (center - q * center) + translation;
    const mat3 rows = transpose(turned);
    const vec4 t0 = vec4(rows[0], turnedTranslation.x), t1 = vec4(rows[1], turnedTranslation.y), t2 = vec4(rows[2], turnedTranslation.z);
    // The bake camera's basis (glm::lookAt with +Y up): f toward the crown, s to the right, u up.
    const vec3 f = -viewDirection;
    const vec3 s = normalize(cross(f, vec3(0.0, 1.0, 0.0)));
    const vec3 u = cross(s, f);
    const int corner = gl_VertexIndex % 6;
    const vec4 rect = viewRects.rects[view];
    // The corner in the cell (v down), then on the sphere's square: x = 2 u - 1, y = 1 - 2 v.
    const vec2 uv = vec2(corner == 1 || corner == 2 || corner == 4 ? rect.z : rect.x, corner == 2 || corner == 4 || corner == 5 ? rect.y : rect.w);
    const vec2 xy = vec2(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y);
    const vec4 p = vec4(center + push.asset.w * (s * xy.x + u * xy.y), 1.0);
    gl_Position = push.viewProj * vec4(dot(t0, p), dot(t1, p), dot(t2, p), 1.0);
    if (kTexelDepth == 0) {
        // Only the depth moves (x, y and w as drawn: the texels keep their pixels).
        const vec4 front = vec4(center + 0.5 * push.asset.w * viewDirection, 1.0);
        const vec4 clip = push.viewProj * vec4(dot(t0, front), dot(t1, front), dot(t2, front), 1.0);
        gl_Position.z = clamp(clip.z / clip.w, 0.0, 1.0) * gl_Position.w;
    }
    outUv = uv;
    outView = view;
    // The light bucket: the light's azimuth in the baked frame (the turned instance's) against bucket
    // 0's (the light the atlas was baked under, in the asset's own frame).
    const vec3 light = normalize(inverse(turned) * push.toLight.xyz);
    const float step = 6.28318530718 / float(kBuckets);
    outBucket = int(mod(round((atan(light.z, light.x) - push.lightColor.w) / step), float(kBuckets)));
    outFade = instances.records[base + 3].x;
    outRow0 = t0;
    outRow1 = t1;
    outRow2 = t2;
    const mat3 normalMatrix = transpose(inverse(turned));
    outNormalColumn0 = normalMatrix[0];
    outNormalColumn1 = normalMatrix[1];
    outNormalColumn2 = normalMatrix[2];
}
