// Canopy -- temporal V for a host's fragment shader (docs/integration.md, "Temporal V: where it lives").
//
// V (the light-map transmittance of canopy_lighting.glsl) of a moving sun flickers frame to frame where
// the map's texels move over the leaves. Blending each light's V with its own history, last frame's V
// at the same surface point, takes most of it out (docs/lights.md, "The moving sun"). The history
// images are the host's (its render targets: one channel of V per light, and the world position of
// the surface each pixel showed), so this include declares no binding: every function takes the
// samplers, matrices and settings as arguments. The host writes, per pixel, the blended V and
// vec4(worldPosition, 1) into this frame's history and reads last frame's through these functions.
#ifndef CANOPY_TEMPORAL_GLSL
#define CANOPY_TEMPORAL_GLSL

// Where world point `p` was in last frame's image: its pixel (continuous, 0..historySize), or
// vec2(-1) when last frame's camera had it behind the eye or off screen. `prevViewProj` is last
// frame's world -> clip.
vec2 canopyTemporalPixel(vec3 p, mat4 prevViewProj, vec2 historySize) {
    const vec4 clip = prevViewProj * vec4(p, 1.0);
    if (!(clip.w > 0.0)) return vec2(-1.0);
    const vec2 pixel = (clip.xy / clip.w * 0.5 + 0.5) * historySize;
    if (any(lessThan(pixel, vec2(0.0))) || any(greaterThanEqual(pixel, historySize))) return vec2(-1.0);
    return pixel;
}

// Whether the history's stored position (xyz world, w 1 = a surface was drawn there) is point `p`
// itself: within `rejectPerDistance` x the camera distance of p (a fixed number of pixel footprints,
// e.g. 2 * tan(fovY / 2) / height per pixel). A camera that moved, or geometry that moved (wind, LOD
// growth), shows another point in that texel: rejected, so the current V is used alone (no ghosting).
bool canopyTemporalSamePoint(vec4 storedPosition, vec3 p, vec3 cameraPosition, float rejectPerDistance) {
    const float tolerance = rejectPerDistance * distance(p, cameraPosition);
    return storedPosition.w > 0.5 && distance(storedPosition.xyz, p) <= tolerance;
}

// The history texel of `p` (nearest) whose stored position is p, from a host position history
// bound as a 2D array (layer `layer`) or as a 2D image; false (texel -1) where there is none.
bool canopyTemporalHistoryTexel(sampler2DArray positions, int layer, vec3 p, mat4 prevViewProj, vec3 cameraPosition,
                                float rejectPerDistance, out ivec3 texel) {
    texel = ivec3(-1);
    const vec2 pixel = canopyTemporalPixel(p, prevViewProj, vec2(textureSize(positions, 0).xy));
    if (pixel.x < 0.0) return false;
    const ivec3 candidate = ivec3(ivec2(pixel), layer);
    if (!canopyTemporalSamePoint(texelFetch(positions, candidate, 0), p, cameraPosition, rejectPerDistance)) return false;
    texel = candidate;
    return true;
}
bool canopyTemporalHistoryTexel(sampler2D positions, vec3 p, mat4 prevViewProj, vec3 cameraPosition, float rejectPerDistance,
                                out ivec2 texel) {
    texel = ivec2(-1);
    const vec2 pixel = canopyTemporalPixel(p, prevViewProj, vec2(textureSize(positions, 0)));
    if (pixel.x < 0.0) return false;
    const ivec2 candidate = ivec2(pixel);
    if (!canopyTemporalSamePoint(texelFetch(positions, candidate, 0), p, cameraPosition, rejectPerDistance)) return false;
    texel = candidate;
    return true;
}

// This frame's V blended with its history (`history` < 0: none, V alone) with weight `weight` on the
// current frame. The acne rule in time: a V of 1 (the texel sees the point at the front of the
// foliage) is taken as it is, and so kept in the history; blending it with a darker history would
// spread one frame's dark texel over the next frames (3.7 % of the exactly lit pixels below 0.9
// instead of 1.0 %, docs/lights.md "The moving sun").
float canopyTemporalBlend(float current, float history, float weight) {
    if (!(history >= 0.0) || !(current < 0.999)) return current;
    return mix(history, current, weight);
}

#endif  // CANOPY_TEMPORAL_GLSL
