// canopy_peers: what each peer method writes into its maps (fragment stages) and how it turns them
// back into the light transmittance at a point (peers_eval.comp). Both sides of each encoding live
// here, next to each other. Depth z is the light-clip depth of LightMapInfo::worldToLight, in [0, 1]
// over the foliage's bounds; every method accumulates optical depth tau = -ln(transparency) per leaf
// fragment, so that the transmittance behind a set of leaves is exp(-sum tau) = prod(transparency).
#ifndef PEERS_GLSL
#define PEERS_GLSL

// The technique ids of the kTechnique specialisation constant (peer_gpu.h: Technique).
const uint kPeerCanopy = 0u;
const uint kPeerDepthPcf = 1u;
const uint kPeerOpacitySlices = 2u;
const uint kPeerDeepOpacity = 3u;
const uint kPeerFourier = 4u;
const uint kPeerMoments = 6u;          // 5 is the wood-only floor (no lookup of its own)
const uint kPeerHashed = 7u;
const uint kPeerHashedTemporal = 8u;

const float kPeerTwoPi = 6.283185307179586;

// Optical depth of one leaf fragment from its opacity (1 - transparency); an opaque leaf
// (transparency 0) is clamped to transparency 1e-6, i.e. tau = 13.8: no light passes in practice.
float peerOpticalDepth(float opacity) {
    const float transparency = clamp(1.0 - opacity, 1.0e-6, 1.0);
    return -log(transparency);
}

float peerTransmittance(float tau) {
    return tau > 0.0 ? exp(-tau) : 1.0;  // NaN -> 1
}

// ---- Opacity shadow maps (Kim & Neumann 2001) ----
// Slice k (0 .. K-1) accumulates the optical depth of the fragments with z <= (k + 1) / K. At a
// point, the optical depth is interpolated linearly in z between the two slice planes around it
// (0 at z = 0, the last slice beyond z = 1). `below` is slice k - 1 (0 for k = 0), `above` slice k.
float peerSliceOpticalDepth(float z, uint slices, float below, float above) {
    const float s = clamp(z, 0.0, 1.0) * float(slices);
    const float k = min(floor(s), float(slices) - 1.0);
    return mix(below, above, clamp(s - k, 0.0, 1.0));
}
// Which slice the interpolation above reads for depth z (the `above` one).
uint peerSliceIndex(float z, uint slices) {
    return uint(min(floor(clamp(z, 0.0, 1.0) * float(slices)), float(slices) - 1.0));
}

// ---- Deep opacity maps (Yuksel & Keyser 2008), three layers ----
// A depth pass gives z0, the first foliage depth per texel. Layer k (0, 1, 2) accumulates the optical
// depth of the fragments with z <= z0 + (k + 1) d (the last layer: every fragment). At a point,
// linear between the layer boundaries z0, z0 + d, z0 + 2d, z0 + 3d; 0 in front of z0; an empty texel
// (z0 = 1, the cleared depth) is unshadowed.
vec3 peerDeepOpacityLayers(float z, float z0, float layerSize, float tau) {
    const float t = (z - z0) / layerSize;
    return vec3(t <= 1.0 ? tau : 0.0, t <= 2.0 ? tau : 0.0, tau);
}
float peerDeepOpacityDepth(float z, float z0, float layerSize, vec3 layers) {
    if (!(z0 < 1.0)) return 0.0;
    const float t = (z - z0) / layerSize;
    if (!(t > 0.0)) return 0.0;
    if (t < 1.0) return layers.x * t;
    if (t < 2.0) return mix(layers.x, layers.y, t - 1.0);
    if (t < 3.0) return mix(layers.y, layers.z, t - 2.0);
    return layers.z;
}

// ---- Fourier opacity maps (Jansen & Bavoil 2010), 7 coefficients ----
// The absorption density along the ray, sigma(z) = sum_i tau_i delta(z - z_i) on [0, 1], as a Fourier
// series sigma(z) ~ a0 / 2 + sum_k a_k cos(2 pi k z) + b_k sin(2 pi k z), k = 1..3, with
// a_k = 2 sum_i tau_i cos(2 pi k z_i), b_k = 2 sum_i tau_i sin(2 pi k z_i): additive per fragment.
// Stored as (a0, a1, b1, a2) and (b2, a3, b3, unused).
void peerFourierCoefficients(float z, float tau, out vec4 first, out vec4 second) {
    const float w = kPeerTwoPi * z;
    first = 2.0 * tau * vec4(1.0, cos(w), sin(w), cos(2.0 * w));
    second = 2.0 * tau * vec4(sin(2.0 * w), cos(3.0 * w), sin(3.0 * w), 0.0);
}
// The optical depth in front of z: the series integrated from 0 to z, clamped at 0 (the truncated
// series rings and can dip below 0).
float peerFourierDepth(float z, vec4 first, vec4 second) {
    const float d = clamp(z, 0.0, 1.0);
    const vec3 a = vec3(first.y, first.w, second.y);
    const vec3 b = vec3(first.z, second.x, second.z);
    float tau = 0.5 * first.x * d;
    for (int k = 1; k <= 3; ++k) {
        const float w = kPeerTwoPi * float(k);
        tau += (a[k - 1] * sin(w * d) + b[k - 1] * (1.0 - cos(w * d))) / w;
    }
    return max(tau, 0.0);
}

// ---- Moment shadow maps for translucent occluders (Peters, Münstermann, Wetzstein & Klein 2016) ----
// The absorbance distribution along the ray, sum_i tau_i delta(z - z_i), by its power moments: each
// fragment adds tau (the zeroth moment b0, an R32F target) and tau * (z, z^2, z^3, z^4) (an RGBA32F
// target), additive blending. At a point the moments are normalised by b0 (a distribution of unit
// mass on [0, 1]), the Hamburger four-moment reconstruction (Peters & Klein 2015, Algorithm 2) gives
// the fraction G of it in front of the point's depth, and T = exp(-b0 G).
vec4 peerMomentsOf(float z, float tau) {
    const float z2 = z * z;
    return tau * vec4(z, z2, z2 * z, z2 * z2);
}

// The moment bias: b' = (1 - a) b + a (0.5, 0.5, 0.5, 0.5), which keeps the Hankel matrix below
// positive definite under rounding (the value of Peters & Klein 2015 for their 64-bit moments as we
// read it; docs/peers.md says what was not re-checked). With 32-bit moments, as here, it errs on the safe
// side; on test_peers' dense slab it moves T by < 1e-4 (the lower bound is the bound itself, not the bias).
const float kPeerMomentBias = 3.0e-5;

// Hamburger 4MSM: with B = [[1, b1, b2], [b1, b2, b3], [b2, b3, b4]] (Cholesky B = L L^T) solve
// B c = (1, zf, zf^2); the roots z2 < z3 of c3 x^2 + c2 x + c1 are, with zf, the support of the
// three-atom distribution with these moments. Its weights, by the Lagrange polynomials through the
// support integrated against (1, b1, b2): w0 = (b2 - b1 (z2 + z3) + z2 z3) / ((zf - z2)(zf - z3)) at zf,
// the others likewise. The atoms strictly in front of zf sum to the sharp lower bound L of the fraction
// in front, L + w0 is the sharp upper bound; G = L + overestimation * w0 (0: the lower bound of the 2015/
// 2016 papers, which excludes a leaf point's own leaf; 0.25: Münstermann et al. 2018's compromise for
// translucent layers, whose lower bound lets light through the front of dense stacks).
float peerMomentFractionInFront(vec4 moments, float zf, float overestimation) {
    const vec4 b = mix(moments, vec4(0.5), kPeerMomentBias);
    const float l22 = sqrt(max(b.y - b.x * b.x, 1.0e-12));
    const float l32 = (b.z - b.x * b.y) / l22;
    const float l33 = sqrt(max(b.w - b.y * b.y - l32 * l32, 1.0e-12));
    const float y2 = (zf - b.x) / l22;
    const float y3 = (zf * zf - b.y - l32 * y2) / l33;
    const float c3 = y3 / l33;
    const float c2 = (y2 - l32 * c3) / l22;
    const float c1 = 1.0 - b.x * c2 - b.y * c3;
    if (abs(c3) < 1.0e-20) return 0.0;  // zf at the distribution's own mean and spread: nothing resolved
    const float p = c2 / c3, q = c1 / c3;
    const float r = sqrt(max(0.25 * p * p - q, 0.0));
    const float z2 = -0.5 * p - r, z3 = -0.5 * p + r;
    const float atZf = (z2 * z3 - b.x * (z2 + z3) + b.y) / ((zf - z2) * (zf - z3));
    float g = overestimation * atZf;                                                          // zf <= z2: L = 0
    if (zf > z3) g = 1.0 - (1.0 - overestimation) * atZf;                                    // L = 1 - w0
    else if (zf > z2) g += (zf * z3 - b.x * (zf + z3) + b.y) / ((z3 - z2) * (zf - z2));     // L = w2
    return g > 0.0 ? min(g, 1.0) : 0.0;  // rounding (and NaN, where zf meets a root) -> 0
}

// `zeroth` = b0 = the texel's total optical depth, `weighted` = b0 * (b1, b2, b3, b4).
float peerMomentTransmittance(float z, float zeroth, vec4 weighted, float overestimation) {
    if (!(zeroth > 1.0e-4)) return 1.0;  // no leaf on this texel (or only a negligible one)
    // Depth is not clamped to the map's [0, 1]: a receiver beyond the farthest leaf must not sit on it.
    return peerTransmittance(zeroth * peerMomentFractionInFront(weighted / zeroth, z, overestimation));
}

// ---- Hashed (stochastic) alpha shadows (Wyman & McGuire 2017; McGuire & Enderton 2011) ----
// One depth map in which a leaf fragment survives with probability opacity = 1 - transparency, by a
// hash of (its world position on a grid of `cell`, its leaf id, the frame's seed): stable while the
// leaf and seed stay (the grid moves with nothing), independent between leaves, texels and seeds.
uint peerHashStep(uint h, uint v) {
    h = (h ^ v) * 0x9E3779B1u;
    return h ^ (h >> 15);
}
float peerHashUnit(vec3 world, float cell, uint leaf, uint seed) {
    const ivec3 c = ivec3(floor(world / cell));
    uint h = peerHashStep(peerHashStep(peerHashStep(0x2545F491u, uint(c.x)), uint(c.y)), uint(c.z));
    h = peerHashStep(peerHashStep(h, leaf), seed);
    h ^= h >> 13;
    h *= 0x85EBCA77u;
    h ^= h >> 16;
    return float(h >> 8) * (1.0 / 16777216.0);  // [0, 1) in 24 bits
}
bool peerHashedSurvives(vec3 world, float cell, uint leaf, uint seed, float opacity) {
    return peerHashUnit(world, cell, leaf, seed) < opacity;
}

#endif  // PEERS_GLSL
