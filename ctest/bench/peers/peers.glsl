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

#endif  // PEERS_GLSL
