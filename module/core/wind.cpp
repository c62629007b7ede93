// The CPU twin of glsl/canopy_wind.glsl (canopy/wind.h). Every function below is the GLSL one
// operation for operation, in float, in the same order; module/CMakeLists.txt compiles this file
// with -ffp-contract=off so that no multiply-add is fused (the GLSL marks the same values `precise`).
#include <canopy/wind.h>

#include <algorithm>
#include <cmath>

namespace canopy::wind {

namespace {

// fract(x) as GLSL defines it: x - floor(x), in float.
float fract(float x) { return x - std::floor(x); }

// fract(frequency * time) in double, rounded to float once; [0, 1) (a value that rounds up to 1
// wraps to 0 so the shader's phase stays below one cycle).
float phase(double frequency, double time) {
    const double cycles = frequency * time;
    const float p = float(cycles - std::floor(cycles));
    return p < 1.f ? p : 0.f;
}

constexpr double kTwoPi = 6.283185307179586;

}  // namespace

const char* problem(const WindDesc& wind) noexcept {
    if (!std::isfinite(wind.time)) return "WindDesc.time must be finite";
    for (float d : wind.direction)
        if (!std::isfinite(d)) return "WindDesc.direction must be finite";
    if (!std::isfinite(wind.strength) || wind.strength < 0.f) return "WindDesc.strength must be finite and >= 0";
    if (!(wind.gust >= 0.f && wind.gust <= 1.f)) return "WindDesc.gust must be in [0, 1]";
    return nullptr;
}

double gustFactor(double time) noexcept {
    // Two incommensurate slow waves, with phases reduced in double before the sine.
    const double a = kGustHz * time, b = kGustSecondHz * time;
    const double g = 0.6 * std::sin(kTwoPi * (a - std::floor(a))) + 0.4 * std::sin(kTwoPi * (b - std::floor(b)) + 1.3);
    return std::clamp(0.5 + 0.5 * g, 0.0, 1.0);
}

layout::WindFrame frameBlock(const WindDesc& wind) noexcept {
    layout::WindFrame block{};
    const double dx = wind.direction[0], dz = wind.direction[2];
    const double length = std::sqrt(dx * dx + dz * dz);
    if (length > 1e-30 && std::isfinite(length)) block.direction = glm::vec4(float(dx / length), 0.f, float(dz / length), 0.f);
    const double strength = double(wind.strength) * (1.0 + double(wind.gust) * gustFactor(wind.time));
    block.direction.w = float(std::clamp(std::isfinite(strength) ? strength : 0.0, 0.0, double(layout::kWindMaxStrength)));
    block.phases = glm::vec4(phase(kTrunkHz, wind.time), phase(kBranchHz, wind.time), phase(kLeafHz, wind.time),
                             phase(kGustHz, wind.time));
    return block;
}

float peakStrength(const WindDesc& wind) noexcept {
    const double peak = double(wind.strength) * (1.0 + double(wind.gust));
    return float(std::clamp(std::isfinite(peak) ? peak : 0.0, 0.0, double(layout::kWindMaxStrength)));
}

float wave(float x) noexcept {
    const float t = fract(x + 0.5f);
    const float tri = std::fabs(t * 2.0f - 1.0f);
    const float smoothTri = tri * tri * (3.0f - 2.0f * tri);
    return smoothTri * 2.0f - 1.0f;
}

glm::vec3 objectDirection(const glm::vec4& row0, const glm::vec4& row1, const glm::vec4& row2, const glm::vec3& u) noexcept {
    const float dx = (row0.x * u.x + row1.x * u.y) + row2.x * u.z;
    const float dz = (row0.z * u.x + row1.z * u.y) + row2.z * u.z;
    const float length2 = dx * dx + dz * dz;
    const float inverse = 1.0f / std::sqrt(length2);
    return length2 > 1e-30f ? glm::vec3(dx * inverse, 0.f, dz * inverse) : glm::vec3(0.f);
}

glm::vec3 pose(const glm::vec3& position, const glm::vec4& pivot, const glm::vec4& weights, const glm::vec3& direction,
               float strength, const glm::vec4& phases) noexcept {
    using namespace layout;
    const float s = std::min(std::max(strength, 0.0f), kWindMaxStrength);
    const float trunk = s * weights.x * (kWindTrunkLean + kWindTrunkSway * wave(phases.x));
    const float branch = s * weights.y * kWindBranchSway * wave(phases.y + weights.z);
    const float flutter = s * pivot.w * kWindLeafAngle * wave(phases.z + weights.w);
    const float rx = position.x - pivot.x;
    const float ry = position.y - pivot.y;
    const float rz = position.z - pivot.z;
    const float along = trunk + branch * kWindBranchAlong;
    glm::vec3 displacement;
    displacement.x = direction.x * along + flutter * (direction.x * ry);
    displacement.y = branch * kWindBranchUp - flutter * (direction.x * rx + direction.z * rz);
    displacement.z = direction.z * along + flutter * (direction.z * ry);
    const glm::vec3 posed = position + displacement;
    return s > 0.0f ? posed : position;
}

float displacementBound(const glm::vec3& position, const glm::vec4& pivot, const glm::vec4& weights, float strength) noexcept {
    using namespace layout;
    const double s = std::clamp(double(strength), 0.0, double(kWindMaxStrength));
    const double branchReach = std::hypot(double(kWindBranchAlong), double(kWindBranchUp));
    const double r = glm::length(glm::dvec3(position) - glm::dvec3(glm::vec3(pivot)));
    const double bound = s * (std::abs(double(weights.x)) * (double(kWindTrunkLean) + double(kWindTrunkSway)) +
                              std::abs(double(weights.y)) * double(kWindBranchSway) * branchReach +
                              std::abs(double(pivot.w)) * double(kWindLeafAngle) * r);
    // A little above the exact bound: the float evaluation of pose rounds each term.
    return float(bound * (1.0 + 1e-5) + 1e-6 * s);
}

}  // namespace canopy::wind
