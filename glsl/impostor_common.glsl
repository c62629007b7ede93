// The far tier's impostors (samples/renderer/impostor_stage.h, docs/lod.md "The far tier"): the view set
// and the dither shared by the impostor shaders and the leaves' shader, so that the leaves and the
// impostor of one tree in its blend band cover complementary pixels.
#ifndef IMPOSTOR_COMMON_GLSL
#define IMPOSTOR_COMMON_GLSL

// A screen-space threshold in [0, 1), a function of the pixel alone: a camera that stands still keeps
// every pixel's choice from frame to frame (no shimmer from the blend), and a fade f shows the
// impostor on about a fraction f of the pixels and the leaves on the rest (interleaved gradient noise:
// evenly spread, no visible grid at a few pixels).
float impostorDither(vec2 pixel) {
    return fract(52.9829189 * fract(dot(floor(pixel), vec2(0.06711056, 0.00583715))));
}

// View v of the set seen from direction (cos e cos a, sin e, cos e sin a), azimuth a = 2 pi i / A and
// elevation e = 90 j / E degrees (j = 0 .. E - 1): i = v % A, j = v / A. The same formulas as
// impostorViewDirection in impostor_atlas.cpp.
vec3 impostorViewDirection(int view, int azimuths, int elevations) {
    const float a = 6.28318530718 * float(view % azimuths) / float(azimuths);
    const float e = 1.57079632679 * float(view / azimuths) / float(elevations);
    return vec3(cos(e) * cos(a), sin(e), cos(e) * sin(a));
}

// The view nearest to the direction `d` (object space, from the crown's centre toward the eye).
int impostorNearestView(vec3 d, int azimuths, int elevations) {
    const vec3 n = normalize(d);
    const float a = atan(n.z, n.x);
    const float e = asin(clamp(n.y, -1.0, 1.0));
    const int i = int(mod(round(a / (6.28318530718 / float(azimuths))), float(azimuths)));
    const int j = clamp(int(round(e / (1.57079632679 / float(elevations)))), 0, elevations - 1);
    return j * azimuths + i;
}

// The octahedral decoding of a unit vector stored as two signed values in [-1, 1].
vec3 impostorOctDecode(vec2 e) {
    vec3 n = vec3(e.x, e.y, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    return normalize(n);
}

#endif  // IMPOSTOR_COMMON_GLSL
