#version 460
#extension GL_GOOGLE_include_directive : require
// The scene renderer's shading.
//  Baseline: Lambert (two-sided for leaves) x depth shadow map + constant ambient.
//  Canopy:   leaves  L_o = A + albedo * sum over the lights of light_k * f_r,k, with f_r = Eq. 6 of
//            L_i = Eq. 4 (or the transmittance or stepped variant) from light k's own map, and A = albedo *
//            baked ambient (Eq. 3, front/back) when the scene has it, else albedo * constant ambient (Eq. 2);
//            receivers (ground, trunk) Lambert x light-map visibility (sect. 3.3), summed the same way;
//            the trunk's own shadow (light 0, when it is directional) comes from the depth shadow map
//            (occluders only) when the host rendered it (frame.options.w = 1), else receivers get the
//            light map's term alone.
//  Lights (scene_lights.glsl): up to 8, directional, spot or point, each with its own Canopy map; the
//  loop over them is unrolled at compile time (kLightCount), and the spot and point code exists only in
//  pipelines whose scene has such a light (kSpotLights, kPointLights).
//  Baked ambient already holds the leaf's base colour factor (C of Eq. 3): it is modulated by the
//  base colour texture and COLOR_0 only, so the factor is not applied twice.
#include "scene_common.glsl"
#include "scene_frame.glsl"
#include "scene_lights.glsl"
#include "canopy_temporal.glsl"
#include "canopy_crown_bounce.glsl"

// The frame's variant, fixed per pipeline (specialization constants, not shader copies): the
// compiler drops the branches a frame never takes, which on a SIMD CPU rasteriser (lavapipe) would
// otherwise all be executed under lane masks. The same values are in FrameUniforms for reference.
layout(constant_id = 0) const int kLighting = 0;      // 0 baseline, 1 Canopy
layout(constant_id = 1) const int kTerms = 3;         // 0 none, 1 ambient, 2 direct, 3 complete
layout(constant_id = 2) const int kModel = 1;         // 0 paper Eq. 4, 1 transmittance, 2 stepped
layout(constant_id = 3) const int kDepthMap = 1;      // 1 = the depth shadow map was rendered
layout(constant_id = 4) const int kPcf = 1;           // 1 = 3x3 PCF, 0 = one tap
layout(constant_id = 5) const int kBakedAmbient = 0;  // 1 = per-vertex baked ambient (Eq. 3)
// Which surfaces this pipeline draws (docs/features.md): 0 = any (the class is read per draw),
// 1 = leaves only, 2 = receivers/occluders only. A scene without receivers gets no pipeline with
// the receiver path at all; a leaf-only pipeline carries no receiver code and vice versa.
layout(constant_id = 6) const int kSurface = 0;
// 1 = also write the per-pixel AOVs (samples/renderer/shader_interface.h, kAovLocation*): world
// position + class, world shading normal, and V of each light, the transmittance applied to its direct light.
layout(constant_id = 7) const int kAovs = 0;
// Light-map and depth-map cascades (FramePlan::cascades): 1 = one map fitted to the scene, read with
// one fetch and no cascade choice (a lane-masked SIMD rasteriser runs every path it is given).
layout(constant_id = 8) const int kCascades = 1;
// 1 = some draw of the scene has a tangent-space normal map (draw.surface.y says which); 0 = no
// normal-map code at all.
layout(constant_id = 10) const int kNormalMaps = 0;
layout(constant_id = 11) const int kLightCount = 1;   // lights shaded, 1..8
layout(constant_id = 12) const int kSpotLights = 0;   // 1 = some light is a spot light
layout(constant_id = 13) const int kPointLights = 0;  // 1 = some light is a point light
// 0 = the paper's lookup (one nearest texel); 1 = directional lights read the model over the 2x2
// texels around the point, blended bilinearly; 2 = over 4x4 texels with cubic B-spline weights
// (canopy_lights.glsl, "a filtered lookup"). One cascade only (a single tree's map).
layout(constant_id = 14) const int kLightFilter = 0;
// 1 = the light maps are a stencil encoding (Rg32fStencil, Rg16UnormStencil): each texel's count N
// comes from lightCounts[k] (scene_lights.glsl); 0 = an RGBA encoding, the count in the map's alpha.
layout(constant_id = 15) const int kStencilCounts = 0;
// 1 = temporal V (RenderSettings::temporalV, docs/lights.md "The moving sun"): each light's V is
// blended with its own history, last frame's V at the same surface point, reprojected through last
// frame's view-projection; the blend is what the BRDF and the AOV use, and what the history keeps.
layout(constant_id = 16) const int kTemporalV = 0;
// The leaf (docs/lighting.md, "The leaf"; RenderSettings::leafModel): 0 = the paper's (Eq. 6: lit side
// (1 + e^{-2s}) C, unlit e^{-2s} C; the light map passes alpha of the sun straight through each leaf),
// 1 = the physical leaf: lit side R = C, unlit side T = t C (draw.leaf.xyz = t per channel), the lamina
// passes nothing straight (only holes do), and what it transmits is diffuse.
layout(constant_id = 17) const int kLeafModel = 1;
// 1 = some leaf transmits (t > 0); 0: every leaf's lamina is opaque, the transmission terms are compiled out.
layout(constant_id = 18) const int kLeafTransmission = 1;
// The physical leaf's multiple scattering (RenderSettings::crownScatter): 1 = leaves also get the sun's
// light other leaves reflected or transmitted (canopyLeafScattered, from the light map's count in
// front and on the ray).
layout(constant_id = 19) const int kCrownScatter = 1;
// 1 = receivers get the sun's light transmitted diffusely through the crown (canopyReceiverScattered).
layout(constant_id = 20) const int kCrownTransmission = 1;
// 1 = receivers' sky is hidden by the crown above them (crownSkyVisibility).
layout(constant_id = 21) const int kSkyOcclusion = 1;
// 1 = leaves also get the sun their lit neighbours scatter (canopyNeighbourSun; the larger of it and
// crown_scatter's stack: both estimate the same scattered light, the stack along the ray only);
// 2 = the same, per leaf side over the bake's neighbour lists (inNeighbourSun*) instead of the mean field.
layout(constant_id = 22) const int kCrownNeighbours = 0;
// 1 = light 0's tree shadows its own leaves from its asset's self-shadow maps (RenderSettings::selfShadowMaps);
// 2 = the same, the two buckets nearest the light blended (RenderSettings::selfShadowBlend).
layout(constant_id = 23) const int kSelfMaps = 0;
// 1 = some draw has COLOR_0: glTF's vertex colour multiplies the base colour (rgb the albedo of every
// class, alpha the coverage); 0 = white, no colour input read.
layout(constant_id = 24) const int kVertexColors = 0;

// The physical leaf's lamina passes nothing straight: its light-map weight is 1 and its transmittance
// constant that of the clamped transparency 1e-6 (canopy::leafLogOverOpacity(0)).
const float kOpaqueLogOverOpacity = log(1.0e-6) / (1.0 - 1.0e-6);
float leafStraightTransparency() { return kLeafModel == 1 ? 0.0 : draw.leaf.x; }
float leafStraightLogOverOpacity() { return kLeafModel == 1 ? kOpaqueLogOverOpacity : draw.leaf.z; }
// The physical leaf's diffuse transmittance factor t per channel (T = t C).
vec3 leafTransmission() { return kLeafTransmission != 0 ? draw.leaf.xyz : vec3(0.0); }

// Per-draw constants come from the CPU (include/canopy/lighting.h): draw.leaf.z =
// leafLogOverOpacity(alpha), draw.leaf.w = leafTransmittedFraction(s_i, s_o); frame.ambientColor.w =
// leafLogOverOpacity(scene alpha) for receivers. A CPU rasteriser would otherwise evaluate the
// uniform log/exp once per fragment.

layout(location = 0) in vec3 inWorldPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inTexcoord;
layout(location = 3) in vec3 inAmbientFront;
layout(location = 4) in vec3 inAmbientBack;
layout(location = 5) in vec4 inTangent;         // xyz world tangent, w handedness (kNormalMaps)
layout(location = 6) in vec2 inNormalTexcoord;  // the normal map's uvs (kNormalMaps)
// The far tier (samples/renderer/impostor_stage.h): the impostor takes this share of the pixels.
#include "impostor_common.glsl"
layout(location = 7) flat in float inImpostorFade;
layout(location = 11) in vec4 inVertexColor;  // COLOR_0 (kVertexColors)
// kCrownNeighbours = 2: the sun the leaf's front's and back's neighbours scatter to them (scene_main.vert).
layout(location = 12) in vec3 inNeighbourSunFront;
layout(location = 13) in vec3 inNeighbourSunBack;

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outAovPosition;     // xyz world position, w class (1 foliage, 2 occluder, 3 receiver)
layout(location = 2) out vec4 outAovNormal;       // xyz world shading normal
layout(location = 3) out vec4 outAovVisibility;   // V of lights 0..3 (x = light 0)
layout(location = 4) out vec4 outAovVisibility4;  // V of lights 4..7 (only with more than 4 lights)
// Temporal V (samples/renderer/shader_interface.h, kTemporalLocation*): this frame's history.
layout(location = 5) out vec4 outHistoryVisibility;   // the blended V of lights 0..3
layout(location = 6) out vec4 outHistoryVisibility4;  // lights 4..7 (only with more than 4 lights)
layout(location = 7) out vec4 outHistoryPosition;     // xyz world position, w 1 = a surface
// Last frame's history (kBindingTemporalHistory): [0] V of lights 0..3, [1] of 4..7, [2] the position.
layout(set = 1, binding = 6) uniform sampler2DArray temporalHistory[3];

// Last frame's V of every light at this fragment's surface point, or false (and -1) where there is
// none: the point projected through last frame's view-projection, the texel it falls in (nearest) kept
// only when it lies on screen and holds a position within the tolerance (temporal.z per unit of camera
// distance: RenderSettings::temporalRejectPixels pixel footprints) of this point. A camera that moved
// shows other points there: rejected, the current V alone (no ghosting); a static camera finds the
// same point in the same texel. Moving geometry (wind, LOD growth) is rejected the same way.
bool temporalHistoryAt(vec3 p, out vec4 history, out vec4 history4) {
    history = vec4(-1.0);
    history4 = vec4(-1.0);
    if (kTemporalV == 0 || !(frame.temporal.y > 0.5)) return false;
    ivec3 texel;
    if (!canopyTemporalHistoryTexel(temporalHistory[2], 0, p, frame.prevViewProj, frame.cameraPosition.xyz, frame.temporal.z, texel))
        return false;
    history = texelFetch(temporalHistory[0], texel, 0);
    if (kLightCount > 4) history4 = texelFetch(temporalHistory[1], texel, 0);
    return true;
}

// The glTF tangent-space normal: n = normalize(T x + B y + N z) with (x, y, z) = (2 texel - 1) scaled
// by (scale, scale, 1), B = cross(N, T) * handedness, T made orthogonal to the interpolated N.
vec3 normalMapped(vec3 geometricNormal) {
    if (kNormalMaps == 0 || draw.surface.y < 0.5) return geometricNormal;
    vec3 t = inTangent.xyz - geometricNormal * dot(geometricNormal, inTangent.xyz);
    if (!(dot(t, t) > 1e-12)) return geometricNormal;
    t = normalize(t);
    vec3 b = cross(geometricNormal, t) * (inTangent.w < 0.0 ? -1.0 : 1.0);
    vec3 m = texture(normalMap, inNormalTexcoord).xyz * 2.0 - 1.0;
    m.xy *= draw.surface.x;
    vec3 n = t * m.x + b * m.y + geometricNormal * m.z;
    return dot(n, n) > 1e-12 ? normalize(n) : geometricNormal;
}

// 1 = lit, 0 = in shadow. Points outside the map's footprint or depth range are lit. With
// cascades: the first layer whose window, less its margin, holds the point (none: lit); the loop
// has a constant bound and constant indices (no divergence, no indexed uniform reads).
float shadowFactor(vec3 worldPosition, vec3 normalTowardsLight) {
    int chosen = -1;
    vec4 params = vec4(0.0), clip = vec4(0.0, 0.0, 0.0, 1.0);
    for (int c = kCascades - 1; c >= 0; --c) {
        const vec4 p = frame.shadowViewProj[c] * vec4(worldPosition + normalTowardsLight * frame.shadowParams[c].x, 1.0);
        // One layer: its whole window (tested below); cascades: the first whose window less its margin holds it.
        if (kCascades == 1 || (c < int(frame.cameraPosition.w) && max(abs(p.x), abs(p.y)) <= 1.0 - frame.shadowParams[c].w)) {
            chosen = c;
            params = frame.shadowParams[c];
            clip = p;
        }
    }
    if (chosen < 0) return 1.0;
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    float depth = ndc.z - params.y;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || depth > 1.0) return 1.0;
    if (kPcf == 0) return texture(shadowMap, vec4(uv, float(chosen), depth));
    float sum = 0.0;
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
            sum += texture(shadowMap, vec4(uv + vec2(x, y) * params.z, float(chosen), depth));
    return sum / 9.0;
}

// What the shading of one fragment needs from its surface.
struct Surface {
    vec3 position;
    vec3 geometricNormal;
    vec3 n;      // the shading normal (a two-sided leaf's turned to the camera)
    vec3 faceNormal;  // the triangle's plane (position derivatives), either side
    // The side of the triangle's winding the camera sees (gl_FrontFacing): the side a leaf's baked
    // ambient and neighbour lists call front (the bake's ID pass takes it the same way). A bent NORMAL
    // may lie on either side of the plane, so it cannot say which side is seen.
    bool frontFaceSeen;
    vec3 planeSeen;   // faceNormal, unit, turned to the camera: the seen side of a leaf's lamina
    bool isLeaf;
    vec3 albedo;      // C (the floor of the crown's stack for a receiver behind it)
};

// Where the point lies on light k's ray through the foliage, for the physical leaf's scattered light:
// the leaves in front of it and on the ray, in whole leaves (the map's count with unit weights). The
// nearest-texel lookup fills it (valid), of one map or of the cascades (a forest); with a filtered
// lookup the scattered terms are left out.
// toMiddle: the distance (world units) from the point towards the light to the middle of the foliage on
// that ray, where a forest's receivers take the crown that shadows them to be (receiverCrownSphere).
struct CanopyRay {
    float front, total;
    bool valid;
    float toMiddle;
};

// Light depth per world unit along a directional light's map (its matrix's depth row).
float lightDepthPerUnit(mat4 worldToLight) { return length(vec3(worldToLight[0][2], worldToLight[1][2], worldToLight[2][2])); }

// The point's place on the texel ray of sample `s` (its leaf's depth on that ray for the stepped
// model); an empty texel: no leaves on the ray, not valid.
CanopyRay canopyRayOf(CanopyLightSample s, vec2 leafDepth, bool isLeaf, float depthPerUnit) {
    if (canopyIsEmpty(s)) return CanopyRay(0.0, 0.0, false, 0.0);
    // Unit weights (the physical lamina): the count is the number of leaves on the ray.
    const float total = isinf(s.count) ? 3.0e38 : max(s.count, 0.0);
    const float front = isLeaf ? (kModel == 2 ? canopySteppedLeafFront(s, leafDepth, 1.0)
                                              : total * canopyDepthFraction(s.zFragment, s.zNear, s.zFar))
                               : (kModel == 2 ? canopySteppedReceiverFront(s, s.zFragment, 1.0)
                                              : total * canopyReceiverFraction(s.zFragment, s.zNear, s.zFar));
    const float toMiddle = depthPerUnit > 0.0 ? (s.zFragment - 0.5 * (s.zNear + s.zFar)) / depthPerUnit : 0.0;
    return CanopyRay(front, total, true, toMiddle);
}

// In the cascades' blend band: the two layers' rays blended as their V are. An empty texel counts
// as no leaves (front = total = 0), where both scattered terms are 0, so the blend fades them out.
CanopyRay canopyRayBlend(CanopyRay first, CanopyRay next, float blend) {
    return CanopyRay(mix(first.front, next.front, blend), mix(first.total, next.total, blend), first.valid || next.valid,
                     next.valid ? (first.valid ? mix(first.toMiddle, next.toMiddle, blend) : next.toMiddle) : first.toMiddle);
}

// The scene's representative leaf as a layer of the crown's stack (frame.crownLayer, computed on the CPU).
CanopyLayer sceneLeafLayer() { return canopyLayerOfBlock(frame.crownLayer); }

// Whether the surface's scattered term (crown_scatter for leaves, crown_transmission for receivers) is
// compiled in, and so needs the point's place on the texel ray.
// A forest's receivers also need it for sky_occlusion (receiverCrownSphere).
bool crownRayWanted(bool isLeaf) {
    return kLeafModel == 1 && (isLeaf ? kCrownScatter != 0 : kCrownTransmission != 0 || kSkyOcclusion != 0);
}

// Light 0's ray at this fragment (directFromLight sets it), and a receiver's crown coverage once one
// of the receiver terms has computed it (-1: not yet): the direct term runs before the ambient one.
CanopyRay sunRay = CanopyRay(0.0, 0.0, false, 0.0);
float receiverCoverage = -1.0;

// Canopy's transmittance from one sample of light k's map: a leaf's L_i (clamped Eq. 4, the
// transmittance variant or the stepped model with the leaf's depth on that texel's ray) or a
// receiver's visibility. ownShare: the share of the leaf itself the map holds at the fragment (1 but
// for LOD's grown leaves read in the whole tree's self-shadow maps, sceneSelfShadow); the stepped
// model takes that much of the leaf's weight off the count.
float canopyTerm(CanopyLightSample s, vec2 leafDepth, bool isLeaf, float ownShare) {
    if (isLeaf) {
        // Eq. 4 as printed grows with the count; used as the light factor L_i it is clamped to
        // [0, 1] (a darkening factor, as the paper describes it).
        if (kModel == 0) return clamp(canopyEq4(s, leafStraightTransparency()), 0.0, 1.0);
        // The stepped model: the leaves in front are represented by the scene's mean transparency
        // (the receivers' constants).
        if (kModel == 2)
            return canopyLeafTransmittanceSteppedK(s, leafDepth, (1.0 - leafStraightTransparency()) * ownShare, 1.0 - frame.canopy.z,
                                                   frame.ambientColor.w);
        return canopyIsEmpty(s) ? 1.0 : canopyTransmittanceK(s.count, canopyDepthFraction(s.zFragment, s.zNear, s.zFar), leafStraightLogOverOpacity());
    }
    if (kModel == 2) return canopyReceiverVisibilitySteppedK(s, 1.0 - frame.canopy.z, frame.ambientColor.w);
    return canopyIsEmpty(s) ? 1.0
                            : canopyTransmittanceK(s.count, canopyReceiverFraction(s.zFragment, s.zNear, s.zFar), frame.ambientColor.w);
}
float canopyTerm(CanopyLightSample s, vec2 leafDepth, bool isLeaf) { return canopyTerm(s, leafDepth, isLeaf, 1.0); }

// The filtered lookup (kLightFilter) of a directional light in `layer` (the one fitted map, or a
// cascade): the model on the 2x2 (4x4) texels around the point, blended (canopy_lights.glsl, "a
// filtered lookup"). `nearest` is the nearest texel's term (the paper's lookup) in the same layer.
// The acne rule: a leaf that its own texel sees at the front of the foliage (V = 1 from the nearest
// texel) stays lit. A neighbouring texel's Zn may belong to another leaf on ITS ray that is not on
// this point's ray; without the rule the blend darkens 4.5 % of the exactly lit leaf pixels instead
// of 0.8 % (docs/lights.md, "The moving sun").
float canopyFilteredTerm(CascadeShading block, sampler2DArray map, usampler2DArray counts, Surface sf, int layer, float nearest) {
    if (sf.isLeaf && nearest >= 0.999) return nearest;
    const bool stencilCode = kStencilCounts != 0;
    const vec2 size = vec2(textureSize(map, 0).xy);
    float sum = 0.0;
    const int side = kLightFilter == 2 ? 4 : 2;
    for (int t = 0; t < side * side; ++t) {
        float weight;
        vec2 toCentre;
        const CanopyLightSample s = stencilCode ? canopyFootprintSampleStencil(map, counts, block, layer, sf.position, t, side, weight, toCentre)
                                                : canopyFootprintSample(map, block, layer, sf.position, t, side, weight, toCentre);
        const vec2 leafDepth = kModel == 2 && sf.isLeaf ? canopyLeafDepthAtOffset(block, layer, size, sf.position, sf.faceNormal, toCentre)
                                                        : vec2(0.0);
        sum += weight * canopyTerm(s, leafDepth, sf.isLeaf);
    }
    return sum;
}

#include "scene_self_shadow.glsl"

// Canopy's transmittance of light k at the surface: the nearest texel (the paper's lookup), or for a
// directional light with kLightFilter the filtered lookup above, in the one map or in each cascade
// the point reads (a forest).
float canopyTransmittanceOf(int k, sampler2DArray map, usampler2DArray counts, Surface sf, bool spotCode, bool pointCode,
                            out CanopyRay ray) {
    const bool stencilCode = kStencilCounts != 0;
    ray = CanopyRay(0.0, 0.0, false, 0.0);
    if (kLightFilter != 0 && kCascades == 1 && sceneLightKind(k) == kLightDirectional) {
        const CascadeShading block = sceneLights.lights[k].canopy;
        // The nearest texel's term, for the acne rule (only leaves use it).
        float nearest = 0.0;
        if (sf.isLeaf) {
            const CanopyLightSample own = sceneLightSample(k, map, counts, sf.position, spotCode, pointCode, stencilCode);
            const vec2 ownDepth = kModel == 2 ? sceneLightLeafDepth(k, map, sf.position, sf.faceNormal, spotCode, pointCode) : vec2(0.0);
            nearest = canopyTerm(own, ownDepth, true);
        }
        return canopyFilteredTerm(block, map, counts, sf, 0, nearest);
    }
    if (kCascades > 1 && sceneLightKind(k) == kLightDirectional) {
        // The sun's cascades (a forest): the cascade holding the point and the next one in the blend
        // band (canopy_cascades.glsl), each with the leaf's plane met on its own texel ray. With
        // self-shadow maps the tree's own leaves come from them and the cascades give the others'.
        const CascadeShading block = sceneLights.lights[k].canopy;
        CanopyLightSample first, next;
        float blend, self = 1.0, ownShare, secondWeight;
        SceneSelfShadowBucket own, second;
        vec3 others;
        if (k == 0 && sceneSelfShadow(sf.position, sf.isLeaf, own, second, secondWeight, others, ownShare)) {
            self = canopyTerm(own.lightSample, own.leafDepth, sf.isLeaf, ownShare);
            if (secondWeight > 0.0) self = mix(self, canopyTerm(second.lightSample, second.leafDepth, sf.isLeaf, ownShare), secondWeight);
            sf.position = others;
            sf.isLeaf = false;
        }
        const int c = stencilCode ? canopyCascadeSamplesStencil(map, counts, block, sf.position, first, next, blend)
                                  : canopyCascadeSamples(map, block, sf.position, first, next, blend);
        if (c < 0) return self;
        const vec2 size = vec2(textureSize(map, 0).xy);
        const bool stepped = kModel == 2 && sf.isLeaf;
        // The nearest texel's term: the lookup itself, or with kLightFilter only a leaf's acne rule.
        const bool nearestUsed = kLightFilter == 0 || sf.isLeaf;
        const bool scattered = crownRayWanted(sf.isLeaf);
        const vec2 firstDepth = stepped ? canopyCascadeLeafDepth(block, size, c, sf.position, sf.faceNormal) : vec2(0.0);
        float v = nearestUsed ? canopyTerm(first, firstDepth, sf.isLeaf) : 0.0;
        if (kLightFilter != 0) v = canopyFilteredTerm(block, map, counts, sf, c, v);
        if (scattered) ray = canopyRayOf(first, firstDepth, sf.isLeaf, lightDepthPerUnit(canopyCascadeMatrix(block, c)));
        if (!(blend > 0.0)) return self * v;
        const vec2 nextDepth = stepped ? canopyCascadeLeafDepth(block, size, c + 1, sf.position, sf.faceNormal) : vec2(0.0);
        float w = nearestUsed ? canopyTerm(next, nextDepth, sf.isLeaf) : 0.0;
        if (kLightFilter != 0) w = canopyFilteredTerm(block, map, counts, sf, c + 1, w);
        if (scattered) ray = canopyRayBlend(ray, canopyRayOf(next, nextDepth, sf.isLeaf, lightDepthPerUnit(canopyCascadeMatrix(block, c + 1))), blend);
        return self * mix(v, w, blend);
    }
    const CanopyLightSample s = sceneLightSample(k, map, counts, sf.position, spotCode, pointCode, stencilCode);
    // The stepped model: the leaf's own plane (the face normal from the position derivatives, not the
    // shading normal) met at the ray of the texel the map was rasterised at.
    const vec2 leafDepth = kModel == 2 && sf.isLeaf ? sceneLightLeafDepth(k, map, sf.position, sf.faceNormal, spotCode, pointCode)
                                                    : vec2(0.0);
    if (crownRayWanted(sf.isLeaf)) {
        const float depthPerUnit = sceneLightKind(k) == kLightDirectional ? lightDepthPerUnit(sceneLights.lights[k].canopy.worldToLight[0]) : 0.0;
        ray = canopyRayOf(s, leafDepth, sf.isLeaf, depthPerUnit);
    }
    return canopyTerm(s, leafDepth, sf.isLeaf);
}

// The crown a receiver at p sees: the scene's one crown (frame.crownSphere), or in a forest
// (frame.crownSkyTransmittance.w = 1: instanced assets) the crown that shadows it from the sun, a sphere
// of the assets' mean crown radius (frame.crownSphere.w) centred where the sun's light-map ray from p
// has the middle of its foliage; none where that ray meets no leaf.
vec4 receiverCrownSphere(vec3 p) {
    if (!(frame.crownSkyTransmittance.w > 0.5)) return frame.crownSphere;
    return sunRay.valid ? vec4(p + frame.toLight.xyz * max(sunRay.toMiddle, 0.0), frame.crownSphere.w) : vec4(0.0);
}

// The crown's terms for a receiver (canopy_lighting.glsl), with its coverage computed once.
float crownCoverage(vec3 p, vec3 n) {
    if (receiverCoverage < 0.0) receiverCoverage = canopyCrownCoverage(receiverCrownSphere(p), p, n);
    return receiverCoverage;
}

// The sky a receiver sees past the crown (sky_occlusion = 1), from its coverage (sf.crownCoverage).
vec3 crownSkyVisibility(Surface sf) {
    return canopyCrownSkyVisibility(receiverCrownSphere(sf.position), crownCoverage(sf.position, sf.n), sceneLeafLayer(), frame.options.z,
                                    frame.crownSkyTransmittance.rgb, sf.position);
}

// Light k's direct contribution to the fragment (to be multiplied by the albedo) and V, the
// transmittance applied to it (the AOV). `map` is lightMaps[k], `counts` lightCounts[k].
// With temporal V and a history (`history` >= 0), V is blended with it before the BRDF uses it.
vec3 directFromLight(int k, sampler2DArray map, usampler2DArray counts, Surface sf, float history, out float visibility) {
    const bool spotCode = kSpotLights != 0, pointCode = kPointLights != 0;
    vec3 radiance;
    const vec3 l = sceneLightToward(k, sf.position, spotCode, pointCode, radiance);
    const float nDotL = max(dot(sf.n, l), 0.0);
    if (kLighting == 0) {
        // Baseline: one directional light. The AOV wants the shadow map's visibility also where the
        // surface faces away from the light.
        visibility = nDotL > 0.0 || kAovs != 0 ? shadowFactor(sf.position, sf.n) : 1.0;
        return nDotL > 0.0 ? radiance * nDotL * visibility : vec3(0.0);
    }
    float occluderShadow = 1.0;
    if (kDepthMap != 0 && k == 0 && sceneLightKind(0) == kLightDirectional) {
        const vec3 n2l = dot(sf.geometricNormal, l) >= 0.0 ? sf.geometricNormal : -sf.geometricNormal;
        occluderShadow = shadowFactor(sf.position, n2l);
    }
    CanopyRay ray;
    visibility = canopyTransmittanceOf(k, map, counts, sf, spotCode, pointCode, ray) * occluderShadow;
    if (k == 0) sunRay = ray;
    if (kTemporalV != 0) visibility = canopyTemporalBlend(visibility, history, frame.temporal.x);  // with its acne rule
    if (kLeafModel == 1) {
        // The physical leaf: R = C on the lit side, T = t C on the other, and the diffuse light the
        // crown scatters (the straight beam is V's). The trunk's own shadow stops the scattered light too.
        if (sf.isLeaf) {
            // A thin lamina reflects the light on the side it is seen from and transmits the light on the
            // other: which side, and the cosine, are the leaf's plane's, not a bent NORMAL's (docs/picture.md,
            // "The Quaternius tree's excess": with NORMAL its cards reflected a sun behind them).
            vec3 leaf = canopyLeafDirect(visibility, sf.planeSeen, l, leafTransmission());
            vec3 scattered = vec3(0.0);
            if (kCrownScatter != 0 && ray.valid)
                scattered = occluderShadow * canopyLeafScattered(sceneLeafLayer(), ray.front, ray.total, sf.planeSeen, l, leafTransmission());
            if (kCrownNeighbours != 0 && k == 0 && sceneLightKind(0) == kLightDirectional) {
                const bool frontSeen = sf.frontFaceSeen;
                // 2: what the side's own neighbours send it (R of its irradiance, T of the other side's).
                const vec3 fromNeighbours =
                    kCrownNeighbours == 2
                        ? (frontSeen ? inNeighbourSunFront + leafTransmission() * inNeighbourSunBack
                                     : inNeighbourSunBack + leafTransmission() * inNeighbourSunFront)
                        : canopyNeighbourSun(frontSeen ? inAmbientFront : inAmbientBack, draw.baseColor.rgb, leafTransmission());
                scattered = max(scattered, fromNeighbours);
            }
            return radiance * (leaf + scattered);
        }
        vec3 receiver = vec3(nDotL * visibility);
        // The crown's underside sends the light it transmits into the whole lower hemisphere: a receiver
        // gets the part its view of the crown covers (1 under a wide crown, the slab's exact answer).
        if (kCrownTransmission != 0 && ray.valid)
            receiver += occluderShadow * crownCoverage(sf.position, sf.n) *
                        canopyReceiverScattered(sceneLeafLayer(), ray.front, ray.total, sf.n, l, sf.albedo);
        return radiance * receiver;
    }
    // s_o: the outgoing distance, taken equal to the leaf thickness (deterministic): draw.leaf.w is
    // e^{-s_i} e^{-s_o} (canopyEq6's transmitted part).
    return sf.isLeaf ? radiance * canopyEq6K(visibility, sf.n, l, draw.leaf.w) : radiance * nDotL * visibility;
}

// Every light, unrolled (the map and counts of each are constant indices into lightMaps, lightCounts).
// `history`: the light's V history (temporal V; -1: none).
#define CANOPY_ADD_LIGHT(k, aov, history, component)                                           \
    if (k < kLightCount) {                                                                     \
        float v;                                                                               \
        direct += directFromLight(k, lightMaps[k], lightCounts[k], sf, history[component], v); \
        aov[component] = v;                                                                    \
    }

void main() {
    // What varies over the surface: the texture times COLOR_0 (glTF: both multiply the base colour
    // factor, alpha too). Baked ambient holds the factor only, so it takes this tint alone.
    const vec4 surfaceTint = (draw.params.z > 0.5 ? texture(baseColorTexture, inTexcoord) : vec4(1.0)) *
                              (kVertexColors != 0 ? inVertexColor : vec4(1.0));
    vec4 albedo = draw.baseColor * surfaceTint;
    if (alphaRejected(albedo.a)) discard;
    if (inImpostorFade > 0.0 && impostorDither(gl_FragCoord.xy) < inImpostorFade) discard;

    Surface sf;
    sf.position = inWorldPosition;
    sf.geometricNormal = normalize(inNormal);
    vec3 toCamera = normalize(frame.cameraPosition.xyz - inWorldPosition);
    bool frontSideSeen = dot(sf.geometricNormal, toCamera) >= 0.0;
    sf.n = normalMapped(sf.geometricNormal);
    // Two-sided surfaces (leaves) are shaded with the normal of the side the camera sees (the whole
    // tangent frame turns with it, as glTF's back faces do).
    if (draw.params.w > 0.5 && !frontSideSeen) sf.n = -sf.n;
    sf.faceNormal = cross(dFdx(inWorldPosition), dFdy(inWorldPosition));
    if (!(dot(sf.faceNormal, sf.faceNormal) > 0.0)) sf.faceNormal = sf.geometricNormal;
    sf.frontFaceSeen = gl_FrontFacing;
    sf.planeSeen = normalize(sf.faceNormal) * (dot(sf.faceNormal, toCamera) >= 0.0 ? 1.0 : -1.0);
    sf.isLeaf = kLighting != 0 && (kSurface == 1 ? true : kSurface == 2 ? false : abs(draw.params.y - kClassFoliage) < 0.5);
    sf.albedo = albedo.rgb;

    const int terms = kTerms;
    const bool wantAmbient = terms == 1 || terms == 3;
    const bool wantDirect = terms == 2 || terms == 3;
    const bool crownHidesSky = wantAmbient && kLighting != 0 && kLeafModel == 1 && kSkyOcclusion != 0 && !sf.isLeaf;
    vec3 color = vec3(0.0);
    // The transmittance applied to each light's direct light (the AOV's V): 1 where nothing attenuates it.
    vec4 visibility = vec4(1.0), visibility4 = vec4(1.0);
    // Temporal V: each light's history at this point (-1: none, the current V alone).
    vec4 history = vec4(-1.0), history4 = vec4(-1.0);
    if (kTemporalV != 0 && wantDirect) temporalHistoryAt(inWorldPosition, history, history4);
    if (terms == 0) {
        color = albedo.rgb;
    } else {
        // Ambient-only frames read no light map at all. The direct term first: a forest's sky occlusion
        // uses the sun's ray it found (sunRay).
        if (wantDirect) {
            vec3 direct = vec3(0.0);
            CANOPY_ADD_LIGHT(0, visibility, history, 0)
            CANOPY_ADD_LIGHT(1, visibility, history, 1)
            CANOPY_ADD_LIGHT(2, visibility, history, 2)
            CANOPY_ADD_LIGHT(3, visibility, history, 3)
            CANOPY_ADD_LIGHT(4, visibility4, history4, 0)
            CANOPY_ADD_LIGHT(5, visibility4, history4, 1)
            CANOPY_ADD_LIGHT(6, visibility4, history4, 2)
            CANOPY_ADD_LIGHT(7, visibility4, history4, 3)
            color += albedo.rgb * direct;
        }
        if (wantAmbient) {
            color += sf.isLeaf && kBakedAmbient != 0 ? surfaceTint.rgb * (sf.frontFaceSeen ? inAmbientFront : inAmbientBack)
                     : crownHidesSky                  ? albedo.rgb * frame.ambientColor.rgb * crownSkyVisibility(sf)
                                                      : albedo.rgb * frame.ambientColor.rgb;
        }
    }
    outColor = vec4(color, 1.0);
    if (kAovs != 0) {
        outAovPosition = vec4(inWorldPosition, draw.params.y + 1.0);  // class: 1 foliage, 2 occluder, 3 receiver
        outAovNormal = vec4(sf.n, 0.0);
        outAovVisibility = visibility;
        if (kLightCount > 4) outAovVisibility4 = visibility4;
    }
    if (kTemporalV != 0) {
        // The history keeps the V shaded (the blend, or a lit reading as it is).
        outHistoryVisibility = visibility;
        if (kLightCount > 4) outHistoryVisibility4 = visibility4;
        outHistoryPosition = vec4(inWorldPosition, 1.0);
    }
}
