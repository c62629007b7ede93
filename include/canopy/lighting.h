// Per-draw and per-frame constants of glsl/canopy_lighting.glsl, computed on the CPU.
// A material that knows its leaf transparency and thickness per draw passes these as uniforms and
// calls canopyTransmittanceK / canopyEq6K, so the shader does not evaluate a uniform log/exp for
// every fragment (which a CPU rasteriser such as lavapipe would do). The GLSL convenience forms
// canopyTransmittance / canopyEq6 compute the same values in the shader. Likewise the crown's
// layer (leafStackLayer) for the physical leaf's crown terms (canopyLayerOfBlock).
#pragma once

#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

namespace canopy {

// log(a) / (1 - a) for the leaf transparency a clamped to [1e-6, 1] (NaN -> 1e-6); its limit -1 at
// a = 1, by a series near 1 where log has lost its relative precision. Always finite and <= -1:
// the extinction per unit of opacity-weighted count in the transmittance model.
float leafLogOverOpacity(float transparency) noexcept;

// e^{-s_i} e^{-s_o} of Eq. 6 (thickness s_i, outgoing distance s_o, each clamped to >= 0).
float leafTransmittedFraction(float thickness, float outDistance) noexcept;

// The crown's layer for canopy_lighting.glsl's stack functions (canopyLayerOfBlock): a diffuse layer
// of reflectance R and transmittance T per channel, clamped as canopyLayerOf clamps them (R to
// [0, 0.999], T to [0, 0.999 - R]: the layers create no light; NaN -> 0), with the Stokes closed
// form's constants. The physical leaf's layer is R = C, T = t C.
layout::LeafStackLayer leafStackLayer(glm::vec3 reflectance, glm::vec3 transmittance) noexcept;

// T_n of a stack of n >= 0 such layers (n = +inf: 0; NaN or n <= 0: 1), per channel: what a
// receiver sees of diffuse light through the stack (canopyStack's Tn, on the CPU).
glm::vec3 leafStackTransmittance(const layout::LeafStackLayer& layer, float n) noexcept;

}  // namespace canopy
