// canopy_lighting.glsl — the shading side of Canopy, for the host's material shaders.
//
// Include it (`#include "canopy_lighting.glsl"`, with glsl/ and include/ on the include path) and
// bind the light map from lightMapInfo() as a sampler2D (nearest, clamp) wherever you like; this
// file declares no bindings. Optional helper:
//     CANOPY_DECLARE_LIGHT_MAP(0, 5)   // layout(set = 0, binding = 5) uniform sampler2D canopyLightMap;
//
// The light map (RGBA32F by default, canopy_layouts.h): Zn = R (min light depth), Zf = 1 - G (max
// light depth), count = A = sum over the leaves on that texel's light ray of their opacity
// (1 - transparency). An empty texel holds (1, 1, 1, 0): Zn = 1 > Zf = 0, count 0. The other
// encodings (LightMapEncoding) are read with canopyFetchLightMapEncoded (RGBA16F,
// R16G16B16A16_UNORM) and canopyFetchLightMapStencil (RG32F / R16G16_UNORM + the stencil count);
// every shading function below takes the decoded sample, whatever the encoding.
//
// Numerical limit: the count is a float sum, exact for integers only up to 2^24 (16,777,216) and
// rounded in an order-dependent way for fractional opacities. Far below any real canopy, but a
// count above 2^24 stops growing by 1 per leaf.
//
// Every function is guarded so that no input (empty texels, single layers, alpha 0 or 1, infinite
// thickness or counts) produces a NaN.
#ifndef CANOPY_LIGHTING_GLSL
#define CANOPY_LIGHTING_GLSL

#include "canopy/canopy_layouts.h"  // the light-map encodings (kLightMapRgba32f ...)

#define CANOPY_DECLARE_LIGHT_MAP(setIndex, bindingIndex) \
    layout(set = setIndex, binding = bindingIndex) uniform sampler2D canopyLightMap;

struct CanopyLightSample {
    float zNear;      // Zn: nearest foliage depth along the light at this texel, [0, 1]
    float zFar;       // Zf: farthest foliage depth
    float count;      // Nc: opacity-weighted leaf count W = sum(1 - alpha_i)
    float zFragment;  // Zx: this fragment's light depth, from the same matrix
    bool inside;      // the fragment projects inside the map's x/y window
};

// True when the texel saw no foliage (or the fragment lies outside the map): unshadowed.
bool canopyIsEmpty(CanopyLightSample s) {
    return !s.inside || (s.zNear > s.zFar && !(s.count > 0.0));
}

// The texel of a map of `size` whose area contains the clip-space point (the texel the rasteriser
// wrote for that point), and whether the point lies inside the map's window (z = 1).
ivec3 canopyLightMapTexel(ivec2 size, vec4 clip) {
    const vec2 texelPos = (clip.xy * 0.5 + 0.5) * vec2(size);
    const ivec2 texel = ivec2(floor(texelPos));
    const bool inside = all(greaterThanEqual(texel, ivec2(0))) && all(lessThan(texel, size));
    return ivec3(clamp(texel, ivec2(0), size - 1), inside ? 1 : 0);
}

// A sample from the stored R (Zn) and G (1 - Zf) and the decoded count.
CanopyLightSample canopyLightSampleOf(vec2 nearAndOneMinusFar, float count, bool inside, float zFragment) {
    CanopyLightSample s;
    s.inside = inside;
    s.zNear = inside ? nearAndOneMinusFar.x : 1.0;
    s.zFar = inside ? 1.0 - nearAndOneMinusFar.y : 0.0;
    s.count = inside ? count : 0.0;
    s.zFragment = zFragment;
    return s;
}

// One texelFetch, for the RGBA encodings (Rgba32f, Rgba16f, Rgba16Unorm): the count is A x countScale
// (LightMapInfo::countScale: 1, or 255 for Rgba16Unorm). worldToLight is LightMapInfo::worldToLight
// (orthographic: w = 1).
CanopyLightSample canopyFetchLightMapScaled(sampler2D map, mat4 worldToLight, vec3 worldPos, float countScale) {
    const vec4 clip = worldToLight * vec4(worldPos, 1.0);
    const ivec3 texel = canopyLightMapTexel(textureSize(map, 0), clip);
    const vec4 m = texelFetch(map, texel.xy, 0);
    return canopyLightSampleOf(m.rg, m.a * countScale, texel.z != 0, clip.z);
}

// The RGBA32F / RGBA16F map (countScale 1).
CanopyLightSample canopyFetchLightMap(sampler2D map, mat4 worldToLight, vec3 worldPos) {
    return canopyFetchLightMapScaled(map, worldToLight, worldPos, 1.0);
}

// How far a depth stored in the map may be from the rasterised one, by encoding (LightMapEncoding,
// canopy_layouts.h): float32 channels keep the depth; R16G16B16A16_UNORM keeps it to one step of
// 1/65535 of the fitted range; half floats to one step of their 10-bit mantissa, 2^-11 below 1
// (the largest step; lavapipe truncates on conversion, so a whole step, not half).
float canopyLightMapDepthTolerance(uint encoding) {
    if (encoding == kLightMapRgba16Unorm || encoding == kLightMapRg16UnormStencil) return 1.0 / 65535.0;
    if (encoding == kLightMapRgba16f) return 1.0 / 2048.0;
    return 0.0;
}

// A texel whose stored Zn and Zf lie within two steps of the encoding is one layer (Zf = Zn), as it
// is in the float map: a 16-bit encoding rounds Zn and 1 - Zf apart, which would turn every
// one-leaf texel into a thin layer and give its own leaf a depth fraction up to 1.
CanopyLightSample canopyOneLayerWithinSteps(CanopyLightSample s, uint encoding) {
    if (s.zFar >= s.zNear && s.zFar - s.zNear <= 2.0 * canopyLightMapDepthTolerance(encoding)) s.zFar = s.zNear;
    return s;
}

// Any RGBA encoding, decoded knowing it (LightMapInfo::encoding and ::countScale).
CanopyLightSample canopyFetchLightMapEncoded(sampler2D map, mat4 worldToLight, vec3 worldPos, float countScale, uint encoding) {
    return canopyOneLayerWithinSteps(canopyFetchLightMapScaled(map, worldToLight, worldPos, countScale), encoding);
}

// Rg32fStencil, Rg16UnormStencil: the depths from the RG map, the count from the stencil image
// (bound as a usampler2D through LightMapInfo::countView): W = N x countScale (the foliage's mean
// opacity). Two texelFetch.
CanopyLightSample canopyFetchLightMapStencil(sampler2D depths, usampler2D counts, mat4 worldToLight, vec3 worldPos,
                                             float countScale) {
    const vec4 clip = worldToLight * vec4(worldPos, 1.0);
    const ivec3 texel = canopyLightMapTexel(textureSize(depths, 0), clip);
    const vec2 m = texelFetch(depths, texel.xy, 0).rg;
    const uint n = texelFetch(counts, texel.xy, 0).r;
    return canopyLightSampleOf(m, float(n) * countScale, texel.z != 0, clip.z);
}

// The same knowing the encoding (Rg16UnormStencil's depths are 16-bit: one-layer texels restored).
CanopyLightSample canopyFetchLightMapStencil(sampler2D depths, usampler2D counts, mat4 worldToLight, vec3 worldPos,
                                             float countScale, uint encoding) {
    return canopyOneLayerWithinSteps(canopyFetchLightMapStencil(depths, counts, worldToLight, worldPos, countScale), encoding);
}

// (Zx - Zn) / (Zf - Zn) clamped to [0, 1], for a LEAF fragment. Zf <= Zn (one layer, or one leaf
// on the texel, or an empty texel) gives 0: the leaf is the front of the foliage. NaN inputs give 0.
float canopyDepthFraction(float zFragment, float zNear, float zFar) {
    if (!(zFar > zNear)) return 0.0;
    const float t = (zFragment - zNear) / (zFar - zNear);
    return t > 0.0 ? min(t, 1.0) : 0.0;
}

// The same fraction for a RECEIVER (ground, trunk, branches; not part of the map): behind the
// foliage (Zx >= Zf) every leaf counts (1), in front (Zx <= Zn) none (0), inside the crown the
// partial estimate. With one layer (Zf == Zn) this is a step at that depth.
float canopyReceiverFraction(float zFragment, float zNear, float zFar) {
    if (zFragment >= zFar) return 1.0;
    if (!(zFragment > zNear)) return 0.0;
    return canopyDepthFraction(zFragment, zNear, zFar);
}

// Eq. 4 exactly as the paper writes it: L = alpha * Nc * (1 - (Zx - Zn) / (Zf - Zn)), with alpha the
// leaf transparency and Nc the count read from the map. An empty texel returns 1 (the light
// unattenuated). Note the paper's form grows with Nc; canopyLeafTransmittance is the variant
// that is monotone in the leaves in front.
float canopyEq4(CanopyLightSample s, float alpha) {
    if (canopyIsEmpty(s)) return 1.0;
    const float f = canopyDepthFraction(s.zFragment, s.zNear, s.zFar);
    const float count = isinf(s.count) ? 3.0e38 : max(s.count, 0.0);
    const float a = alpha > 0.0 ? min(alpha, 1.0) : 0.0;  // NaN -> 0
    return a * count * (1.0 - f);
}

// log(alpha) / (1 - alpha) for alpha in [1e-6, 1]; -1 at alpha = 1 (the limit), by series near 1
// where float log() has lost its relative precision.
float canopyLogOverOpacity(float alpha) {
    const float x = 1.0 - alpha;  // exact for alpha in [0.5, 1] (Sterbenz)
    if (x < 1.0e-2) return -(1.0 + x * (1.0 / 2.0 + x * (1.0 / 3.0 + x * (1.0 / 4.0 + x * (1.0 / 5.0)))));
    return log(alpha) / x;
}

// Transmittance through the leaves in front ("sound variant"): the map holds W = sum(1 - alpha_i);
// with this leaf's transparency alpha as the representative of the leaves on the ray, the ray holds
// W / (1 - alpha) leaves, a fraction f of them in front, and each passes alpha of the light:
//     T = alpha ^ ((W / (1 - alpha)) * f) = exp(W * f * log(alpha) / (1 - alpha)).
// Guards: alpha is clamped to >= 1e-6 (opaque leaves: T -> 0 smoothly, log finite); alpha -> 1 uses
// the limit log(alpha)/(1-alpha) -> -1, so T = exp(-W f) (and T = 1 when W = 0: the 0/0 of
// W / (1 - alpha) never forms); W <= 0 or NaN -> 1; f = 0 -> 1 even for infinite W; exponents below
// -87 give exactly 0 (exp would underflow).
// The same with the per-draw constant logOverOpacity = canopyLogOverOpacity(clamped alpha) given by
// the host (canopy::leafLogOverOpacity in include/canopy/lighting.h computes it on the CPU).
float canopyTransmittanceK(float weightedCount, float fraction, float logOverOpacity) {
    if (!(weightedCount > 0.0) || !(fraction > 0.0)) return 1.0;
    const float exponent = weightedCount * min(fraction, 1.0) * logOverOpacity;
    return exponent > -87.0 ? exp(exponent) : 0.0;
}

float canopyTransmittance(float weightedCount, float alpha, float fraction) {
    const float a = alpha > 1.0e-6 ? min(alpha, 1.0) : 1.0e-6;  // NaN -> 1e-6 too
    return canopyTransmittanceK(weightedCount, fraction, canopyLogOverOpacity(a));
}

// Light reaching a leaf fragment: T over the leaves in front of it (f from canopyDepthFraction).
float canopyLeafTransmittance(CanopyLightSample s, float alpha) {
    if (canopyIsEmpty(s)) return 1.0;
    return canopyTransmittance(s.count, alpha, canopyDepthFraction(s.zFragment, s.zNear, s.zFar));
}

// Sect. 3.3 receiver term: visibility of a non-leaf surface. sceneAlpha is a scene-wide
// representative leaf transparency (a uniform of the host). Outside the map or on an empty texel: 1.
float canopyReceiverVisibility(CanopyLightSample s, float sceneAlpha) {
    if (canopyIsEmpty(s)) return 1.0;
    return canopyTransmittance(s.count, sceneAlpha, canopyReceiverFraction(s.zFragment, s.zNear, s.zFar));
}

// ---- The stepped model (docs/lighting.md, "The stepped model") ----
// The leaves on a texel's ray are discrete: one of them IS at Zn and one IS at Zf. So the number of
// leaves in front of a depth is a step function that jumps by a whole leaf at Zn and at Zf, with
// the N - 2 others spread evenly between. For a leaf fragment (its own leaf among the N):
//     own leaf at Zn: 0 in front;   at Zf: N - 1;   between: 1 + (N - 3) t,   t = (z - Zn) / (Zf - Zn),
// for a receiver (not in the map): in front of Zn 0, behind Zf N, between 1 + (N - 2) t.
// The count between the ends is a whole number of leaves too: (N - 3) t is the mean of the
// binomial count of the others in front, and the light error is smallest at its median, a whole
// number. canopySmoothWholeLeaves moves the estimate towards it while keeping the shading
// continuous (floor + smoothstep of the fraction: C1, equal at whole counts).
// Counting in opacity-weighted units (the map's W; a leaf weighs o = 1 - alpha): the own leaf's
// weight is known exactly (o), the end leaves take the representative weight o as well.
// Which leaf is "at Zn" must be decided on the texel's own ray: a point on a tilted leaf lies up to
// ~0.7 texel from the texel centre the map was rasterised at, so its own depth differs from the
// depth its leaf wrote there. canopyLeafDepthAtTexelCentre extrapolates the leaf's plane to that
// centre (from the leaf's normal), which makes the comparison with Zn and Zf exact up to the
// rasteriser's rounding (the returned tolerance).

// floor(k) + smoothstep(0, 1, fract(k)) for k >= 0: whole counts stay, the rest is pulled towards
// the nearer whole count. Monotone and continuous.
float canopySmoothWholeLeaves(float k) {
    const float whole = floor(k);
    const float f = k - whole;
    return whole + f * f * (3.0 - 2.0 * f);
}

// Light depth of the plane through worldPos with normal worldNormal, at the centre of the texel of
// `map` the point falls in (the ray the map's Zn, Zf and count describe), and a tolerance for
// comparing it with the map's depths: x = depth, y = tolerance. worldToLight must be Canopy's fit
// (LightMapInfo::worldToLight: orthogonal rows, w = 1). A leaf seen almost edge-on by the light (its
// plane nearly contains the light direction) has no usable plane depth: the depth moves at most
// half the depth range per texel, and its tolerance grows with the slope. This form takes the map's
// size in texels (also a layer of a cascaded map, canopy_cascades.glsl); the forms below its sampler.
vec2 canopyLeafDepthAtTexelCentreOfSize(vec2 size, mat4 worldToLight, vec3 worldPos, vec3 worldNormal) {
    const vec4 clip = worldToLight * vec4(worldPos, 1.0);
    const vec2 texelPos = (clip.xy * 0.5 + 0.5) * size;
    const vec2 toCentre = floor(texelPos) + 0.5 - texelPos;  // in texels, each component in (-0.5, 0.5]
    // The normal in light clip space (inverse transpose of the linear part; rows are orthogonal).
    const vec3 row0 = vec3(worldToLight[0][0], worldToLight[1][0], worldToLight[2][0]);
    const vec3 row1 = vec3(worldToLight[0][1], worldToLight[1][1], worldToLight[2][1]);
    const vec3 row2 = vec3(worldToLight[0][2], worldToLight[1][2], worldToLight[2][2]);
    const vec3 n = vec3(dot(row0, worldNormal) / dot(row0, row0), dot(row1, worldNormal) / dot(row1, row1),
                        dot(row2, worldNormal) / dot(row2, row2));
    // Depth change per texel along x and y: -(n.xy / n.z) * (2 / size). |n.z| is kept above a
    // floor so the slope stays finite; the clamp bounds what an edge-on leaf can move.
    const float nz = abs(n.z) > 1.0e-20 ? n.z : 1.0e-20;
    vec2 slope = -(n.xy / nz) * (2.0 / size);
    slope = clamp(slope, vec2(-0.5), vec2(0.5));
    const float depth = clip.z + dot(slope, toCentre);
    // The rasteriser snaps vertices to 1/256 texel (lavapipe, most GPUs: 8 sub-pixel bits): the depth
    // it interpolates at the centre moves by up to that much of the slope; plus float rounding.
    const float tolerance = 2.0e-6 + (abs(slope.x) + abs(slope.y)) * (1.0 / 128.0);
    return vec2(depth, tolerance);
}

vec2 canopyLeafDepthAtTexelCentre(sampler2D map, mat4 worldToLight, vec3 worldPos, vec3 worldNormal) {
    return canopyLeafDepthAtTexelCentreOfSize(vec2(textureSize(map, 0)), worldToLight, worldPos, worldNormal);
}

// The same with the map's encoding: the tolerance also covers the stored depth's rounding.
vec2 canopyLeafDepthAtTexelCentre(sampler2D map, mat4 worldToLight, vec3 worldPos, vec3 worldNormal, uint encoding) {
    return canopyLeafDepthAtTexelCentre(map, worldToLight, worldPos, worldNormal) + vec2(0.0, canopyLightMapDepthTolerance(encoding));
}

// Opacity-weighted leaves in front of a LEAF whose own weight is `opacity` (1 - its transparency)
// and whose depth on the texel's ray is depthAndTolerance (canopyLeafDepthAtTexelCentre); the other
// leaves weigh othersOpacity each (a scene-wide representative, 1 - the mean transparency: with
// mixed transparencies the leaves in front are not like this one).
float canopySteppedLeafFront(CanopyLightSample s, vec2 depthAndTolerance, float opacity, float othersOpacity) {
    if (canopyIsEmpty(s) || !(s.count > 0.0)) return 0.0;
    const float w = isinf(s.count) ? 3.0e38 : s.count;
    const float o = opacity > 1.0e-6 ? min(opacity, 1.0) : 1.0e-6;  // NaN -> 1e-6
    const float r = othersOpacity > 1.0e-6 ? min(othersOpacity, 1.0) : 1.0e-6;
    const float z = depthAndTolerance.x, tolerance = depthAndTolerance.y;
    if (!(z > s.zNear + tolerance)) return 0.0;      // the front leaf (also NaN depths)
    const float others = max(w - o, 0.0);            // every leaf on the ray but this one
    if (!(s.zFar > s.zNear) || z >= s.zFar - tolerance) return others;  // the back leaf
    const float t = (z - s.zNear) / (s.zFar - s.zNear);
    // In leaves of weight r: 1 (the front leaf) + the others between the ends in front of z.
    const float between = min(max(others - 2.0 * r, 0.0) / r, 3.0e38) * t;
    return min(r * (1.0 + canopySmoothWholeLeaves(between)), others);
}

// Every leaf weighing like this one.
float canopySteppedLeafFront(CanopyLightSample s, vec2 depthAndTolerance, float opacity) {
    return canopySteppedLeafFront(s, depthAndTolerance, opacity, opacity);
}

// Opacity-weighted leaves in front of a RECEIVER at depth zReceiver; sceneOpacity is the scene's
// representative leaf weight (1 - sceneAlpha).
float canopySteppedReceiverFront(CanopyLightSample s, float zReceiver, float sceneOpacity) {
    if (canopyIsEmpty(s) || !(s.count > 0.0)) return 0.0;
    const float w = isinf(s.count) ? 3.0e38 : s.count;
    if (!(zReceiver > s.zNear)) return 0.0;
    if (!(s.zFar > s.zNear) || zReceiver >= s.zFar) return w;
    const float o = sceneOpacity > 1.0e-6 ? min(sceneOpacity, 1.0) : 1.0e-6;
    const float t = (zReceiver - s.zNear) / (s.zFar - s.zNear);
    const float between = min(max(w - 2.0 * o, 0.0) / o, 3.0e38) * t;
    return min(o * (1.0 + canopySmoothWholeLeaves(between)), w);
}

// Light reaching a leaf fragment under the stepped model, with the per-draw constant
// logOverOpacity = canopyLogOverOpacity(alpha) (canopy::leafLogOverOpacity): T = exp(W_front k).
float canopyLeafTransmittanceSteppedK(CanopyLightSample s, vec2 depthAndTolerance, float opacity, float logOverOpacity) {
    return canopyTransmittanceK(canopySteppedLeafFront(s, depthAndTolerance, opacity), 1.0, logOverOpacity);
}

// The same where leaves differ: this leaf weighs `opacity`, the others are represented by the
// scene's othersOpacity = 1 - sceneAlpha and othersLogOverOpacity = canopyLogOverOpacity(sceneAlpha)
// (the receivers' constants).
float canopyLeafTransmittanceSteppedK(CanopyLightSample s, vec2 depthAndTolerance, float opacity, float othersOpacity,
                                      float othersLogOverOpacity) {
    return canopyTransmittanceK(canopySteppedLeafFront(s, depthAndTolerance, opacity, othersOpacity), 1.0,
                                othersLogOverOpacity);
}

float canopyLeafTransmittanceStepped(CanopyLightSample s, vec2 depthAndTolerance, float alpha) {
    const float a = alpha > 1.0e-6 ? min(alpha, 1.0) : 1.0e-6;
    return canopyLeafTransmittanceSteppedK(s, depthAndTolerance, 1.0 - a, canopyLogOverOpacity(a));
}

// Receiver visibility under the stepped model (same guards as canopyReceiverVisibility).
float canopyReceiverVisibilitySteppedK(CanopyLightSample s, float sceneOpacity, float logOverOpacity) {
    return canopyTransmittanceK(canopySteppedReceiverFront(s, s.zFragment, sceneOpacity), 1.0, logOverOpacity);
}

float canopyReceiverVisibilityStepped(CanopyLightSample s, float sceneAlpha) {
    const float a = sceneAlpha > 1.0e-6 ? min(sceneAlpha, 1.0) : 1.0e-6;
    return canopyReceiverVisibilitySteppedK(s, 1.0 - a, canopyLogOverOpacity(a));
}

// Eq. 6: f_r = (1 + e^{-s_i} e^{-s_o}) * L * (N . w') on the lit side. N is the normal of the face
// being shaded (flip it with gl_FrontFacing for two-sided leaves), toLight = w' = -light direction,
// both unit length; thickness s_i and outgoing distance s_o are clamped to >= 0.
// Decision: on the face turned away from the light (N . w' < 0) only the light transmitted through
// the leaf reaches the viewer, so that side gets the transmitted part alone,
//     e^{-s_i} e^{-s_o} * L * max(-N . w', 0),
// which keeps back-lit leaves from going black without lighting them like the front.
// Eq. 6 with the per-draw constant transmitted = e^{-s_i} e^{-s_o} given by the host
// (canopy::leafTransmittedFraction in include/canopy/lighting.h).
float canopyEq6K(float lightIn, vec3 normal, vec3 toLight, float transmitted) {
    const float nDotL = dot(normal, toLight);
    const float L = max(lightIn, 0.0);
    if (nDotL >= 0.0) return (1.0 + transmitted) * L * nDotL;
    return transmitted * L * (-nDotL);
}

float canopyEq6(float lightIn, vec3 normal, vec3 toLight, float thickness, float outDistance) {
    return canopyEq6K(lightIn, normal, toLight, exp(-max(thickness, 0.0)) * exp(-max(outDistance, 0.0)));
}

// Eq. 2: L_o = A_Omega + f_r * L_i. The ambient term is Canopy's baked per-vertex colour (Eq. 3),
// front or back by the facing of the fragment; `direct` is canopyEq6(...) and lightColor the
// light's radiance.
vec3 canopyEq2(vec3 ambientFront, vec3 ambientBack, bool frontFacing, vec3 lightColor, float direct) {
    return (frontFacing ? ambientFront : ambientBack) + lightColor * direct;
}

// ---- The physical leaf (docs/lighting.md, "The leaf") ----
// One leaf behind every term: it reflects R = C and transmits T = t C diffusely (the thin leaf of
// glTF's KHR_materials_diffuse_transmission; t = diffuseTransmissionFactor x its colour factor), and
// the holes of its alpha mask let light through straight and uncoloured. Its lamina passes no light
// straight: the light map's straight transmittance V is then the holes' alone (the map's alpha test
// leaves them out, and each leaf counts a whole 1).

// The direct light on a physical leaf, per unit light colour and without C (the caller multiplies by
// the albedo): the side turned to the light reflects (R = C: cos), the other side transmits
// (T = t C: t cos). `transmission` is t (a factor, or per channel t times the colour factor).
vec3 canopyLeafDirect(float lightIn, vec3 normal, vec3 toLight, vec3 transmission) {
    const float nDotL = dot(normal, toLight);
    const float L = max(lightIn, 0.0);
    if (nDotL >= 0.0) return vec3(L * nDotL);
    return max(transmission, vec3(0.0)) * (L * -nDotL);
}

// A stack of n identical diffuse layers, each reflecting R and transmitting T (per channel): the
// closed form of the one-dimensional adding solution (R_{n+1} = R_n + T_n^2 R / (1 - R_n R),
// T_{n+1} = T_n T / (1 - R_n R)), continuous in n >= 0 (Stokes' solution): with
//     A = (1 + R^2 - T^2) / 2,  B = sqrt(A^2 - R^2),  q = T / (1 - A + B)  (q = e^{-K}, the decay per layer),
//     R_n = R (1 - q^{2n}) / D,  T_n = 2 B q^n / D,  D = A (1 - q^{2n}) + B (1 + q^{2n}).
// n = 0 gives R_0 = 0, T_0 = 1; R = 0 gives T_n = T^n. The layers must not create light: R + T is
// kept below 1 (a leaf of C near 1 with t > 0 would otherwise amplify).
struct CanopyLayer {
    vec3 R, T, A, B, logQ, q;
};

CanopyLayer canopyLayerOf(vec3 reflectance, vec3 transmittance) {
    CanopyLayer l;
    l.R = clamp(reflectance, vec3(0.0), vec3(0.999));
    l.T = clamp(transmittance, vec3(0.0), vec3(0.999) - l.R);
    l.A = 0.5 * (1.0 + l.R * l.R - l.T * l.T);
    l.B = sqrt(max(l.A * l.A - l.R * l.R, vec3(1.0e-12)));
    l.q = max(l.T / max(1.0 - l.A + l.B, vec3(1.0e-12)), vec3(1.0e-30));
    l.logQ = log(l.q);
    return l;
}

// The layer from its per-frame constants (canopy::leafStackLayer, include/canopy/lighting.h: the same
// values computed once on the CPU, so no fragment evaluates canopyLayerOf's sqrt, log and divisions).
CanopyLayer canopyLayerOfBlock(LeafStackLayer block) {
    return CanopyLayer(block.reflectance.rgb, block.transmittance.rgb, block.a.rgb, block.b.rgb, block.logQ.rgb, block.q.rgb);
}

// R_n and T_n of the stack whose q^n is `power` (in [0, 1]): one layer more is power * l.q, one less
// power / l.q (at most 1), without another exp.
void canopyStackOfPower(CanopyLayer l, vec3 power, out vec3 Rn, out vec3 Tn) {
    const vec3 q = clamp(power, vec3(0.0), vec3(1.0));
    const vec3 x = q * q;
    const vec3 d = l.A * (1.0 - x) + l.B * (1.0 + x);
    Rn = l.R * (1.0 - x) / d;
    Tn = 2.0 * l.B * q / d;
}

// q^n for n >= 0 layers (n = +inf: 0; NaN: 1, no layers).
vec3 canopyStackPower(CanopyLayer l, float n) { return exp(l.logQ * (n > 0.0 ? n : 0.0)); }

// R_n and T_n of n layers.
void canopyStack(CanopyLayer l, float n, out vec3 Rn, out vec3 Tn) { canopyStackOfPower(l, canopyStackPower(l, n), Rn, Tn); }

// The diffuse light inside a stack of `total` layers under a sun of unit irradiance on the stack:
// x = the irradiance coming down onto the interface below `above` layers, y = the irradiance coming
// up onto it (reflected by the layers below, with `floorReflectance` under the last one: the ground,
// or 0), per channel. The adding solution: down = T_a / (1 - R_a R_b), up = R_b down, with R_b the
// reflectance of the layers below (and of the floor under them).
// The same with the stacks given by their powers q^above and q^(total - above) (canopyStackPower).
void canopyStackFluxesOfPowers(CanopyLayer l, vec3 abovePower, vec3 belowPower, vec3 floorReflectance, out vec3 down, out vec3 up) {
    vec3 Ra, Ta, Rb, Tb;
    canopyStackOfPower(l, abovePower, Ra, Ta);
    canopyStackOfPower(l, belowPower, Rb, Tb);
    // The floor seen through the layers below: R_b + T_b^2 g / (1 - R_b g).
    const vec3 g = clamp(floorReflectance, vec3(0.0), vec3(0.999));
    Rb += Tb * Tb * g / (1.0 - Rb * g);
    down = Ta / (1.0 - Ra * Rb);
    up = Rb * down;
}

void canopyStackFluxes(CanopyLayer l, float above, float total, vec3 floorReflectance, out vec3 down, out vec3 up) {
    canopyStackFluxesOfPowers(l, canopyStackPower(l, above), canopyStackPower(l, total - above), floorReflectance, down, up);
}

// The sun's light that other leaves have scattered (reflected or transmitted) onto a physical leaf
// with `front` leaves in front of it on the light's ray and `total` on the ray (the light map's
// count, canopySteppedLeafFront), per unit light colour and without C, like canopyLeafDirect: the
// leaf is a layer of the one-dimensional stack along the ray (Zinke et al. 2008's dual-scattering
// idea: the scatterers in front of the point give the forward-scattered light), its lit side under
// the diffuse light coming down from the leaves in front, the other side under the light the leaves
// behind send back. The straight beam (V, the direct term) is not in it. `layer`: the scene's
// representative leaf (R = C, T = t C); `transmission` = this leaf's t.
vec3 canopyLeafScattered(CanopyLayer layer, float front, float total, vec3 normal, vec3 toLight, vec3 transmission) {
    vec3 down, up, downBehind, upBehind;
    // Two exps for the four stacks: the interface behind the leaf has one layer more above, one less below.
    const vec3 above = canopyStackPower(layer, front), below = canopyStackPower(layer, total - front);
    canopyStackFluxesOfPowers(layer, above, below, vec3(0.0), down, up);
    canopyStackFluxesOfPowers(layer, above * layer.q, total - front >= 1.0 ? below / layer.q : vec3(1.0), vec3(0.0), downBehind,
                              upBehind);
    // Onto its lit side: what comes down less the straight beam, all of it at the front (front = 0).
    const vec3 litSide = max(down - vec3(max(1.0 - front, 0.0)), vec3(0.0));
    const vec3 otherSide = upBehind;
    const float c = dot(normal, toLight);
    const vec3 t = max(transmission, vec3(0.0));
    return abs(c) * (c >= 0.0 ? litSide + t * otherSide : t * litSide + otherSide);
}

// The sun's light that has passed through the leaves as diffuse light onto a RECEIVER with `front`
// leaves in front of it (canopySteppedReceiverFront with unit weights) of `total` on the ray, per unit
// light colour and without the receiver's albedo: its face towards the light gets what comes down
// (less the straight beam), its face away what the leaves behind send back up. Behind the crown
// (front = total) the floor under the stack is the receiver itself (`albedo`): the light bounced
// between the ground and the crown's underside is in it.
vec3 canopyReceiverScattered(CanopyLayer layer, float front, float total, vec3 normal, vec3 toLight, vec3 albedo) {
    vec3 down, up;
    const bool behind = front >= total;
    canopyStackFluxes(layer, front, total, behind ? albedo : vec3(0.0), down, up);
    const vec3 diffuseDown = max(down - vec3(max(1.0 - front, 0.0)), vec3(0.0));
    const float c = dot(normal, toLight);
    return c >= 0.0 ? c * diffuseDown : (behind ? vec3(0.0) : -c * up);
}

// ---- The crown as a sphere of foliage (the receivers' terms: crown_transmission, sky_occlusion) ----
// `crownSphere`: xyz the foliage's centre, w its radius (0: no crown; the sample renderer's
// FrameUniforms::crownSphere is the centre of the foliage's box and the mean of its half extents).

// The cosine-weighted part of a receiver's hemisphere (point p, unit normal n) the crown covers:
// (r/d)^2 cos(the angle to its centre) from outside (exact for a sphere above the horizon), 1 from
// inside, 0 without a crown. The crown's underside sends what it transmits into this part
// (canopyReceiverScattered times it), and hides this part of the sky (canopyCrownSkyVisibility).
float canopyCrownCoverage(vec4 crownSphere, vec3 p, vec3 n) {
    const float r = crownSphere.w;
    if (!(r > 0.0)) return 0.0;
    const vec3 offset = crownSphere.xyz - p;
    const float d = length(offset);
    return d > r ? min((r * r) / (d * d), 1.0) * max(dot(n, offset) / d, 0.0) : 1.0;
}

// The part of the sky a receiver at p sees past the crown, per channel, given its `coverage`
// (canopyCrownCoverage at p, computed once per fragment for both receiver terms): 1 - F (1 - T_n).
// Through the crown the sky arrives as through the one-dimensional stack of the leaves a ray meets
// (T_n of `layer`, diffuse light in, diffuse light out): from outside n = `meanLeavesOnRay` on
// average, whose T_n is the same for every point (`outsideTransmittance`, canopy::leafStackTransmittance
// on the CPU); from inside every direction meets leaves, n from the point's distance to the surface
// (3/4 of the mean count per radius, the mean chord being 4/3 of it).
vec3 canopyCrownSkyVisibility(vec4 crownSphere, float coverage, CanopyLayer layer, float meanLeavesOnRay,
                              vec3 outsideTransmittance, vec3 p) {
    const float r = crownSphere.w;
    if (!(r > 0.0)) return vec3(1.0);
    const vec3 offset = crownSphere.xyz - p;
    const float distanceSquared = dot(offset, offset);
    if (distanceSquared > r * r) return 1.0 - coverage * (1.0 - outsideTransmittance);
    const float leaves = meanLeavesOnRay * 0.75 * sqrt(max(r * r - distanceSquared, 0.0)) / r;
    vec3 stackReflectance, stackTransmittance;
    canopyStack(layer, leaves, stackReflectance, stackTransmittance);
    return 1.0 - coverage * (1.0 - stackTransmittance);
}

#endif  // CANOPY_LIGHTING_GLSL
