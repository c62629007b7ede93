// CPU twins of canopy_lighting.glsl's per-draw constants (include/canopy/lighting.h).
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

}  // namespace canopy
