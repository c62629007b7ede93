// canopy_wind.glsl — the wind deformation Canopy ships, for the host's vertex shaders AND Canopy's
// light-pass vertex shader (glsl/light_pass.vert), so that the pose in the light map is the pose the
// host draws. The CPU twin is include/canopy/wind.h (canopy::wind::pose): the same operations in the
// same order, for tests and for tools that need the posed geometry (canopy render --save-posed).
//
// Include it with glsl/ and include/ on the include path. Per vertex the host reads a WindVertex
// (canopy_layouts.h: pivot, weights; canopy::scene::computeWindWeights makes them from the tree), per
// frame a WindFrame (canopy::wind::frameBlock(WindDesc), computed in double on the CPU: the shader sees
// phases in [0, 1), never the time, so a time of 1e7 s poses as precisely as a time of 0). Then
//     vec3 dir = canopyWindObjectDirection(modelRow0, modelRow1, modelRow2, wind.direction.xyz);
//     vec3 posed = canopyWindPose(inPosition, inWindPivot, inWindWeights, dir, wind.direction.w, wind.phases);
// with the rows of the object -> world matrix (row-major 3x4, as canopy.h's transforms) and the
// object-space result going through the host's usual transform.
//
// Bit-for-bit: every intermediate is `precise` (no fused multiply-add, no reassociation), divisions
// are written as products with a reciprocal and dot/cross/normalize are spelled out, so two shaders
// that include this file compute identical bits from identical inputs, and the CPU twin (compiled
// without contraction) matches them to the rounding of the device's reciprocal and square root
// (exact on lavapipe; ctest test_wind measures it).
//
// The model (constants in canopy_layouts.h): a trunk that leans with the wind and sways about the
// lean (same phase for the whole tree, reach weights.x = h^2 / H), branches that sway along the wind
// and up (phase per branch, reach weights.y = distance from the trunk axis), leaves that flutter about
// their pivot by a small rotation about the horizontal axis across the wind (phase per leaf). Waves
// are smoothed triangle waves (period 1, range [-1, 1]). The strength is clamped to
// [0, kWindMaxStrength]: the displacement is bounded for any strength. Strength 0 returns the input
// position itself (bit for bit: the rest pose).
#ifndef CANOPY_WIND_GLSL
#define CANOPY_WIND_GLSL

#include "canopy/canopy_layouts.h"

// Smoothed triangle wave of period 1 in [-1, 1]: fract, abs and a cubic, no transcendental (the
// CPU twin reproduces it exactly).
float canopyWindWave(float x) {
    precise float t = fract(x + 0.5);
    precise float tri = abs(t * 2.0 - 1.0);
    precise float smoothTri = tri * tri * (3.0 - 2.0 * tri);
    precise float wave = smoothTri * 2.0 - 1.0;
    return wave;
}

// The horizontal unit direction (object space, +Y up) the wind blows in for an instance whose
// object -> space-S rows are row0..row2, with `u` the wind vector in space S: transpose(M) * u with
// its Y component dropped, normalised; zero when the wind is vertical in object space. For rotations
// and uniform scales transpose(M) * w is the object-space image of the world direction w (the scale
// drops out in the normalisation). Canopy's light pass folds CPU instances with the cascade's matrix
// L and passes u = L^-T w, which gives the same transpose(M_world) * w.
vec3 canopyWindObjectDirection(vec4 row0, vec4 row1, vec4 row2, vec3 u) {
    precise float dx = (row0.x * u.x + row1.x * u.y) + row2.x * u.z;
    precise float dz = (row0.z * u.x + row1.z * u.y) + row2.z * u.z;
    precise float length2 = dx * dx + dz * dz;
    precise float inverse = 1.0 / sqrt(length2);
    precise vec3 direction = length2 > 1e-30 ? vec3(dx * inverse, 0.0, dz * inverse) : vec3(0.0);
    return direction;
}

// The posed object-space position. `direction` from canopyWindObjectDirection, `strength` and
// `phases` from the WindFrame (direction.w, phases).
vec3 canopyWindPose(vec3 position, vec4 pivot, vec4 weights, vec3 direction, float strength, vec4 phases) {
    precise float s = min(max(strength, 0.0), kWindMaxStrength);
    precise float trunk = s * weights.x * (kWindTrunkLean + kWindTrunkSway * canopyWindWave(phases.x));
    precise float branch = s * weights.y * kWindBranchSway * canopyWindWave(phases.y + weights.z);
    precise float flutter = s * pivot.w * kWindLeafAngle * canopyWindWave(phases.z + weights.w);
    // Flutter: a rotation by `flutter` radians (small-angle form) about a = cross(+Y, direction) =
    // (dz, 0, -dx) through the pivot: flutter * cross(a, r), r = position - pivot.
    precise float rx = position.x - pivot.x;
    precise float ry = position.y - pivot.y;
    precise float rz = position.z - pivot.z;
    precise float along = trunk + branch * kWindBranchAlong;
    precise vec3 displacement;
    displacement.x = direction.x * along + flutter * (direction.x * ry);
    displacement.y = branch * kWindBranchUp - flutter * (direction.x * rx + direction.z * rz);
    displacement.z = direction.z * along + flutter * (direction.z * ry);
    precise vec3 posed = position + displacement;
    return s > 0.0 ? posed : position;
}

#endif
