#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_common.glsl"
#include "scene_frame.glsl"
#include "canopy_wind.glsl"

// Shared with scene_main.frag: without baked ambient the two ambient inputs are never read (the
// renderer packs a 32-byte vertex and aliases them onto the position; the driver drops the fetch).
layout(constant_id = 5) const int kBakedAmbient = 0;
// RenderSettings::wind: the vertex is posed by glsl/canopy_wind.glsl exactly as Canopy's light pass
// poses it (in object space, the wind's direction turned into the instance's frame), so the leaves
// drawn are the leaves shadowed.
layout(constant_id = 9) const int kWind = 0;
// 1 = some draw has a normal map: the tangent and the normal map's uvs are passed on (else the two
// inputs alias the position and are never read).
layout(constant_id = 10) const int kNormalMaps = 0;
// 1 = self-shadow maps (scene_self_shadow.glsl): the object-space position, light and slot are passed on.
layout(constant_id = 23) const int kSelfMaps = 0;
// 1 = some draw has COLOR_0 (glTF's vertex colour): passed on to multiply the base colour; 0: the input
// aliases the position and is never read, the fragment stage takes white.
layout(constant_id = 24) const int kVertexColors = 0;
// 2 = the sun a leaf side's neighbours scatter to it, per side from the bake's neighbour lists (set 1,
// binding 9, two vec4 per vertex: front, back), passed on to scene_main.frag (1 = its mean field there).
layout(constant_id = 22) const int kCrownNeighbours = 0;
layout(set = 1, binding = 9, std430) readonly buffer NeighbourSun {
    vec4 neighbourSun[];
};

layout(location = 0) in vec3 inPosition;   // object space (world space for primitives drawn once)
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inTexcoord;
layout(location = 3) in vec3 inAmbientFront;
layout(location = 4) in vec3 inAmbientBack;
layout(location = 5) in vec4 inTangent;         // as stored (object space for an instanced asset), w handedness
layout(location = 6) in vec2 inNormalTexcoord;
// The instance (samples/renderer/shader_interface.h, InstanceRecord): object -> world rows.
layout(location = 7) in vec4 inRow0;
layout(location = 8) in vec4 inRow1;
layout(location = 9) in vec4 inRow2;
// Level of detail (shader_interface.h, LodInstance): x the leaf growth of the instance's level, y the
// far tier's fade; (0, 0) without LOD (a stride-0 zero record).
layout(location = 10) in vec2 inLodInstance;
// Level of detail (docs/lod.md): the vertex's leaf centre (without LOD the pipeline aliases it onto
// the position).
layout(location = 13) in vec3 inLeafCentre;
layout(location = 14) in vec4 inColor;  // COLOR_0, RGBA16 UNORM (white in draws without it)

layout(location = 0) out vec3 outWorldPosition;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec2 outTexcoord;
layout(location = 3) out vec3 outAmbientFront;
layout(location = 4) out vec3 outAmbientBack;
layout(location = 5) out vec4 outTangent;
layout(location = 6) out vec2 outNormalTexcoord;
// The far tier's fade of the instance (samples/renderer/impostor_stage.h; 0 in static records).
layout(location = 7) flat out float outImpostorFade;
layout(location = 8) out vec3 outObjectPosition;
layout(location = 9) flat out vec4 outSelfShadowLight;  // xyz light 0's way in the object frame, w world units per object unit
layout(location = 10) flat out int outSelfShadowSlot;    // DrawPush surface.z - 1 (-1: no maps)
layout(location = 11) out vec4 outVertexColor;           // COLOR_0 (kVertexColors)
layout(location = 12) out vec3 outNeighbourSunFront;     // kCrownNeighbours = 2: the leaf's sides' neighbours' sun
layout(location = 13) out vec3 outNeighbourSunBack;
layout(location = 14) flat out float outLeafGrowth;      // the level's growth g (1: full detail or no LOD; scene_self_shadow.glsl)

vec3 posedPosition(vec3 position) {
    if (kWind == 0) return position;
    const vec3 direction = canopyWindObjectDirection(inRow0, inRow1, inRow2, frame.windDirection.xyz);
    return canopyWindPose(position, windVertices[2 * gl_VertexIndex], windVertices[2 * gl_VertexIndex + 1], direction,
                          frame.windDirection.w, frame.windPhases);
}

void main() {
    // Level of detail: a kept leaf grows about its centre as Canopy's light pass grows it
    // (glsl/light_pass.vert), before the wind poses it; a growth of 0 (static records) or 1 draws the
    // position as given, bit for bit.
    const float growth = inLodInstance.x;
    const vec3 position = growth > 0.0 && growth != 1.0 ? inLeafCentre + (inPosition - inLeafCentre) * growth : inPosition;
    const vec4 p = vec4(posedPosition(position), 1.0);
    outWorldPosition = vec3(dot(inRow0, p), dot(inRow1, p), dot(inRow2, p));
    // Normals go through the inverse transpose of the rows' 3x3 A. Its rows are the cofactor rows
    // r1 x r2, r2 x r0, r0 x r1 over det A: the cofactors alone are finite when det = 0 (a flattened
    // instance), and signed by det they point the normals out of a mirrored instance's surface too.
    const vec3 cofactor0 = cross(inRow1.xyz, inRow2.xyz), cofactor1 = cross(inRow2.xyz, inRow0.xyz), cofactor2 = cross(inRow0.xyz, inRow1.xyz);
    const float det = dot(inRow0.xyz, cofactor0);
    const float mirror = det < 0.0 ? -1.0 : 1.0;
    const vec3 normalRow0 = mirror * cofactor0, normalRow1 = mirror * cofactor1, normalRow2 = mirror * cofactor2;
    const vec3 n = vec3(dot(normalRow0, inNormal), dot(normalRow1, inNormal), dot(normalRow2, inNormal));
    // A flattened instance maps some normals to zero: keep the object's direction (never a NaN downstream).
    outNormal = dot(n, n) > 1e-30 ? n : (dot(inNormal, inNormal) > 1e-30 ? inNormal : vec3(0.0, 1.0, 0.0));
    outTexcoord = inTexcoord;
    outAmbientFront = kBakedAmbient != 0 ? inAmbientFront : vec3(0.0);
    outAmbientBack = kBakedAmbient != 0 ? inAmbientBack : vec3(0.0);
    outNeighbourSunFront = kCrownNeighbours == 2 ? neighbourSun[2 * gl_VertexIndex].rgb : vec3(0.0);
    outNeighbourSunBack = kCrownNeighbours == 2 ? neighbourSun[2 * gl_VertexIndex + 1].rgb : vec3(0.0);
    if (kNormalMaps != 0) {
        // The tangent turns with the instance (the rows); a mirror flips the handedness, as
        // scene::transformPrimitive does for flattened copies.
        const vec3 t = vec3(dot(inRow0.xyz, inTangent.xyz), dot(inRow1.xyz, inTangent.xyz), dot(inRow2.xyz, inTangent.xyz));
        outTangent = vec4(t, mirror * inTangent.w);
    } else {
        outTangent = vec4(0.0);
    }
    outNormalTexcoord = kNormalMaps != 0 ? inNormalTexcoord : vec2(0.0);
    outImpostorFade = inLodInstance.y;
    // The light's way in the object frame: A^-1 d, d = -toLight, through the signed cofactor rows (canopy_self_shadow.glsl).
    const vec3 objectLight = normalRow0 * -frame.toLight.x + normalRow1 * -frame.toLight.y + normalRow2 * -frame.toLight.z;
    outObjectPosition = kSelfMaps != 0 ? p.xyz : vec3(0.0);
    outSelfShadowLight = kSelfMaps != 0 && dot(objectLight, objectLight) > 0.0 ? vec4(normalize(objectLight), pow(abs(det), 1.0 / 3.0)) : vec4(0.0);
    outSelfShadowSlot = kSelfMaps != 0 ? int(draw.surface.z + 0.5) - 1 : -1;
    outVertexColor = kVertexColors != 0 ? inColor : vec4(1.0);
    outLeafGrowth = growth > 0.0 ? growth : 1.0;
    gl_Position = frame.viewProj * vec4(outWorldPosition, 1.0);
}
