#version 460
#extension GL_GOOGLE_include_directive : require
// Light-space pass (paper sect. 3.2-3.3), vertex stage: object -> world with the instance's rows,
// then world -> light clip space with the orthographic, texel-snapped matrix fitted on the CPU.
// For instances given as CPU arrays the CPU has already folded the light matrix into the rows (in
// double, so a forest at 1e4 m keeps its sub-texel precision) and pc.worldToLight is the identity.
// Everything a fragment needs that is constant per leaf travels flat, so the fragment stage does no
// interpolation work for it.
#include "canopy/canopy_layouts.h"
#include "canopy_wind.glsl"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;
// false when every leaf is opaque (docs/features.md): each leaf then weighs exactly 1 = 1 - 0, the
// opacity attribute is not fetched (the pipeline does not even bind it) and the count is a plain count.
layout(constant_id = kSpecCountWeighting) const bool kCountWeighting = true;

// true: the map-initialising draw (light_pass.cpp, "initialisation"): one triangle covering the
// whole map from gl_VertexIndex 0..2; the vertex inputs are not read.
layout(constant_id = kSpecLightMapInitDraw) const bool kInitDraw = false;

// true: the mesh has wind streams and the frame has wind: each vertex is posed in object space by
// glsl/canopy_wind.glsl, the include the host's own shaders use (docs/wind.md). false: no wind code.
layout(constant_id = kSpecWind) const bool kWind = false;
// Level of detail (docs/lod.md): the mesh has a leaf-centre stream, and pc.maskCutoff.z grows each
// leaf about its centre. false: the stream is not fetched.
layout(constant_id = kSpecLeafGrowth) const bool kLeafGrowth = false;

// kLightDirectional: orthographic layers, depth = the projected z. kLightSpot, kLightPoint: the
// rows' position relative to the light goes to the fragment stage, which stores its distance.
layout(constant_id = kSpecLightType) const uint kLightType = kLightDirectional;

layout(location = kAttrPosition) in vec3 inPosition;
layout(location = kAttrTexcoord) in vec2 inTexcoord;
layout(location = kAttrMaskLayer) in uint inMaskLayer;
layout(location = kAttrOpacity) in float inOpacity;  // 1 - leaf transparency
layout(location = kAttrInstanceRow0) in vec4 inInstanceRow0;  // object -> world (or -> light clip), row 0
layout(location = kAttrInstanceRow1) in vec4 inInstanceRow1;
layout(location = kAttrInstanceRow2) in vec4 inInstanceRow2;
layout(location = kAttrWindPivot) in vec4 inWindPivot;      // canopy_layouts.h WindVertex
layout(location = kAttrWindWeights) in vec4 inWindWeights;
layout(location = kAttrLeafCentre) in vec3 inLeafCentre;  // object space

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat out float vOpacity;
layout(location = 1) out vec2 vTexcoord;
layout(location = 2) flat out uint vMaskLayer;
layout(location = 3) out vec3 vFromLight;  // spot, point: the position relative to the light (perspective-correct)

void main() {
    if (kInitDraw) {
        const vec2 corner = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));  // (0,0) (2,0) (0,2)
        gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
        vOpacity = 0.0;
        vTexcoord = vec2(0.0);
        vMaskLayer = kMaskNone;
        vFromLight = vec3(0.0);
        return;
    }
    // Level of detail: the leaf grows about its centre (before the wind poses it), as the host grows it
    // for shading, so a kept leaf drawn there lies exactly within its grown copy here (never behind
    // itself; docs/lod.md). A growth of exactly 1 keeps the given position bit for bit (LOD at full
    // detail = no LOD).
    const float growth = pc.maskCutoff.z;
    vec3 position = kLeafGrowth && growth != 1.0 ? inLeafCentre + (inPosition - inLeafCentre) * growth : inPosition;
    if (kWind) {
        // pc.windVector.xyz is in the rows' space (light_frame.cpp), so the object-space direction
        // is transpose(object -> world) * the world wind for host and folded rows alike.
        const vec3 direction = canopyWindObjectDirection(inInstanceRow0, inInstanceRow1, inInstanceRow2, pc.windVector.xyz);
        position = canopyWindPose(position, inWindPivot, inWindWeights, direction, pc.windVector.w, pc.windPhases);
    }
    const vec4 object = vec4(position, 1.0);
    const vec3 world = vec3(dot(inInstanceRow0, object), dot(inInstanceRow1, object), dot(inInstanceRow2, object));
    // Spot, point: CPU rows are folded light-relative (localLight.xyz = 0), host rows map to world.
    const vec3 fromLight = kLightType == kLightDirectional ? world : world - pc.localLight.xyz;
    gl_Position = pc.worldToLight * vec4(fromLight, 1.0);
    vFromLight = kLightType == kLightDirectional ? vec3(0.0) : fromLight;
    // The count weight of the draw: the kept leaves carry the dropped ones' opacity (x 1 is exact).
    vOpacity = (kCountWeighting ? inOpacity : 1.0) * pc.maskCutoff.y;
    // Without masks the two outputs are constants the compiler folds away.
    vTexcoord = kUseAlphaMask ? inTexcoord : vec2(0.0);
    vMaskLayer = kUseAlphaMask ? inMaskLayer : kMaskNone;
}
