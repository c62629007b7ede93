// Per-draw constants of glsl/canopy_lighting.glsl, computed on the CPU.
// A material that knows its leaf transparency and thickness per draw passes these as uniforms and
// calls canopyTransmittanceK / canopyEq6K, so the shader does not evaluate a uniform log/exp for
// every fragment (which a CPU rasteriser such as lavapipe would do). The GLSL convenience forms
// canopyTransmittance / canopyEq6 compute the same values in the shader.
#pragma once

namespace canopy {

// log(a) / (1 - a) for the leaf transparency a clamped to [1e-6, 1] (NaN -> 1e-6); its limit -1 at
// a = 1, by a series near 1 where log has lost its relative precision. Always finite and <= -1:
// the extinction per unit of opacity-weighted count in the transmittance model.
float leafLogOverOpacity(float transparency) noexcept;

// e^{-s_i} e^{-s_o} of Eq. 6 (thickness s_i, outgoing distance s_o, each clamped to >= 0).
float leafTransmittedFraction(float thickness, float outDistance) noexcept;

}  // namespace canopy
