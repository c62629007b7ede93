// The example host's scene, in one place: the tree asset, where its instances stand and the two
// lights. samples/host_integration/main.cpp draws it; ctest/test_host_integration.cpp rebuilds the
// same scene for its ray cast (the scene is the sample's input, not its output). An engine brings
// its own foliage; this is a procedural stand-in.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <array>
#include <cmath>
#include <cstdint>

namespace host_demo {

inline constexpr uint32_t kMapSize = 128;        // texels per side of each light's map
inline constexpr uint32_t kFrames = 3;           // frames the host renders (the sun turns between them)
inline constexpr uint32_t kImageWidth = 192, kImageHeight = 144;
inline constexpr float kLeafTransparency = 0.3f;  // every leaf of the asset; the opacity stream holds 1 - this

inline canopy::scene::ProceduralTreeParams treeParams() {
    canopy::scene::ProceduralTreeParams params;
    params.leafCount = 800;
    params.ground = false;
    params.leafTransparency = kLeafTransparency;
    return params;
}

// One instance: yaw about +Y (radians), uniform scale, where its base stands.
struct Placement {
    float yaw, scale, x, z;
};
inline constexpr uint32_t kInstanceCount = 4;
// Close enough that the crowns shade each other under the low sun.
inline constexpr std::array<Placement, kInstanceCount> kPlacements{{
    {0.0f, 1.0f, -2.6f, -2.4f},
    {1.1f, 0.85f, 2.8f, -2.0f},
    {2.3f, 1.1f, -2.2f, 2.6f},
    {4.0f, 0.9f, 2.5f, 2.9f},
}};

// The object -> world affine of an instance, canopy.h's layout: three rows [m00 m01 m02 tx | ...].
inline std::array<float, 12> instanceTransform(const Placement& p) {
    const float c = std::cos(p.yaw) * p.scale, s = std::sin(p.yaw) * p.scale;
    return {c, 0.f, s, p.x, 0.f, p.scale, 0.f, 0.f, -s, 0.f, c, p.z};
}

// The sun of frame `frame`: low in the west, turning a little every frame.
inline canopy::LightDesc sunLight(uint32_t frame) {
    const float azimuth = 0.5f + 0.02f * float(frame);
    canopy::LightDesc sun;
    sun.type = canopy::LightType::Directional;
    sun.direction[0] = std::cos(azimuth);
    sun.direction[1] = -0.6f;
    sun.direction[2] = std::sin(azimuth);
    return sun;
}

// A spot light in front of the forest, above the camera, aimed at the middle of the crowns.
inline canopy::LightDesc spotLight() {
    canopy::LightDesc spot;
    spot.type = canopy::LightType::Spot;
    spot.position[0] = -4.f;
    spot.position[1] = 9.f;
    spot.position[2] = 12.f;
    const float target[3] = {0.f, 4.f, 0.f};
    for (int i = 0; i < 3; ++i) spot.direction[i] = target[i] - spot.position[i];
    spot.range = 30.f;
    spot.nearDistance = 0.5f;
    spot.outerConeDegrees = 30.f;
    spot.innerConeDegrees = 24.f;
    return spot;
}

}  // namespace host_demo
