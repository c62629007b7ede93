// The CPU twin of glsl/canopy_wind.glsl, and the per-frame wind block both sides read.
//
// frameBlock turns a canopy::WindDesc (canopy.h: time in seconds as a double, direction, strength,
// gust) into the WindFrame the shaders read (canopy_layouts.h). The light pass calls it for
// LightPassFrame::wind; a host calls it for its own uniforms, so both sides see the same floats.
// Phases are fract(frequency * time) computed in double: the shader never sees the time, only four
// numbers in [0, 1) whose float rounding is 6e-8 cycles whatever the time (a double holds the
// fraction of frequency * time to 2^-52 * frequency * time cycles: 4e-9 at 1e7 s for the fastest
// frequency, 3 Hz; 1e-5 cycles only beyond 1e10 s, three centuries).
//
// objectDirection and pose are canopyWindObjectDirection and canopyWindPose operation for
// operation (module/core/wind.cpp is compiled without floating-point contraction), for tests and
// for tools that need the posed geometry on the CPU (canopy::scene::poseScene).
#pragma once

#include <canopy/canopy.h>
#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

namespace canopy::wind {

// The model's frequencies (Hz): trunk sway, branch sway, leaf flutter, and the two of the gust.
inline constexpr double kTrunkHz = 0.23, kBranchHz = 0.87, kLeafHz = 3.1, kGustHz = 0.071, kGustSecondHz = 0.19;

// Why `wind` cannot be used, or null: time, direction, strength and gust finite; strength >= 0;
// gust in [0, 1]; the direction non-zero once its vertical part is removed is NOT required (a
// vertical wind only sways branches).
const char* problem(const WindDesc& wind) noexcept;

// The gust factor at time t, in [0, 1]: the strength of that instant is strength * (1 + gust * g).
double gustFactor(double time) noexcept;
// The block for the shaders: direction (horizontal unit, or zero) and the strength of this instant
// (gust applied, clamped to [0, kWindMaxStrength]); the four phases.
layout::WindFrame frameBlock(const WindDesc& wind) noexcept;
// The largest strength the wind reaches over time: min(strength * (1 + gust), kWindMaxStrength). Light-map
// fits grow the foliage bounds by the displacement at this strength, so gusts never change the fit.
float peakStrength(const WindDesc& wind) noexcept;

// canopyWindWave.
float wave(float x) noexcept;
// canopyWindObjectDirection: the rows of the object -> space-S transform, u the wind vector in S.
glm::vec3 objectDirection(const glm::vec4& row0, const glm::vec4& row1, const glm::vec4& row2, const glm::vec3& u) noexcept;
// canopyWindPose.
glm::vec3 pose(const glm::vec3& position, const glm::vec4& pivot, const glm::vec4& weights, const glm::vec3& direction,
               float strength, const glm::vec4& phases) noexcept;
// An upper bound of |pose(...) - position| over every direction, phase and time at `strength`
// (clamped as pose clamps it): s * (weights.x * (lean + sway) + weights.y * branchSway * |(along, up)|
// + pivot.w * leafAngle * |position - pivot|).
float displacementBound(const glm::vec3& position, const glm::vec4& pivot, const glm::vec4& weights, float strength) noexcept;

}  // namespace canopy::wind
