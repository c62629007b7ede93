// CPU twins of canopy_lighting.glsl's per-draw and per-frame constants (include/canopy/lighting.h).
#include <canopy/lighting.h>

#include <algorithm>
#include <cmath>

namespace canopy {

float leafLogOverOpacity(float transparency) noexcept {
    const double a = transparency > 1e-6f ? std::min(double(transparency), 1.0) : 1e-6;
    const double x = 1.0 - a;
    if (x < 1e-2) return float(-(1.0 + x * (1.0 / 2.0 + x * (1.0 / 3.0 + x * (1.0 / 4.0 + x * (1.0 / 5.0))))));
    return float(std::log(a) / x);
}

float leafTransmittedFraction(float thickness, float outDistance) noexcept {
    const double si = thickness > 0.f ? double(thickness) : 0.0;  // NaN -> 0
    const double so = outDistance > 0.f ? double(outDistance) : 0.0;
    return float(std::exp(-(si + so)));
}

namespace {
// x clamped to [lo, hi], NaN -> lo (std::clamp would pass NaN through).
double clampedOrLow(float x, double lo, double hi) { return x > lo ? std::min(double(x), hi) : lo; }
}  // namespace

layout::LeafStackLayer leafStackLayer(glm::vec3 reflectance, glm::vec3 transmittance) noexcept {
    layout::LeafStackLayer l{};
    for (int c = 0; c < 3; ++c) {
        // The same clamps and floors as canopyLayerOf (canopy_lighting.glsl), in double.
        const double R = clampedOrLow(reflectance[c], 0.0, 0.999);
        const double T = clampedOrLow(transmittance[c], 0.0, std::max(0.999 - R, 0.0));
        const double A = 0.5 * (1.0 + R * R - T * T);
        const double B = std::sqrt(std::max(A * A - R * R, 1e-12));
        const double q = std::max(T / std::max(1.0 - A + B, 1e-12), 1e-30);
        l.reflectance[c] = float(R);
        l.transmittance[c] = float(T);
        l.a[c] = float(A);
        l.b[c] = float(B);
        l.q[c] = float(q);
        l.logQ[c] = float(std::log(q));
    }
    return l;
}

glm::vec3 leafStackTransmittance(const layout::LeafStackLayer& layer, float n) noexcept {
    const double layers = n > 0.f ? double(n) : 0.0;  // NaN -> no layers
    glm::vec3 out;
    for (int c = 0; c < 3; ++c) {
        const double power = std::exp(double(layer.logQ[c]) * layers);  // q^n; +inf layers: 0
        const double A = layer.a[c], B = layer.b[c];
        out[c] = float(2.0 * B * power / (A * (1.0 - power * power) + B * (1.0 + power * power)));
    }
    return out;
}

}  // namespace canopy
