// The far tier's atlas of one tree asset (docs/lod.md, "The far tier"): the asset's foliage seen from
// a fixed set of directions, made once per asset by the sample renderer's own passes (a SceneRenderer
// over the asset alone, one frame per view and light bucket, read back), never rasterised on the CPU.
//
// The view set: A azimuths x E elevations (0, 90/E, ... degrees), a narrow-angle camera at 50 crown
// radii from the crown's centre, +Y up. Far trees are seen from a few degrees above the horizon and
// every instance has its own yaw, so the set spends its views on azimuth; the top view is left out
// (a tree straight below the camera is near, hence drawn as leaves).
// Per texel: the surface point (object space, which is also the depth), the shading normal the full
// tree showed (a leaf's turned to the camera), the albedo, the ambient term as the leaves showed it
// (Eq. 3's baked colour when the scene has it, else albedo x the constant ambient) and, per light
// bucket, the V the full tree's leaves had from its own light map (the crown's own density and
// depths) and the crown's scattered sun they had beyond V (crown_scatter / crown_neighbours: their
// direct light less canopyLeafDirect's V part, per unit albedo and light colour). Light buckets: B
// azimuths of light 0 in the asset's frame at light 0's elevation (bucket 0 = light 0 as created): an instance's yaw turns the sun in its frame, which a bucket follows.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "render_settings.h"
#include "vulkan_host.h"

namespace canopy::render {

struct ImpostorLayout {
    uint32_t azimuths = 8, elevations = 3, cell = 32, buckets = 8;
    uint32_t views() const { return azimuths * elevations; }
    uint64_t texels() const { return uint64_t(views()) * cell * cell; }
    // The atlas' words (impostor_interface.glsl): 6 per texel, then V per bucket and texel, 2 a word,
    // then (from scatteredSunWord) the scattered sun per bucket and texel, one rgb9e5 word each.
    uint64_t scatteredSunWord() const { return 6 * texels() + (texels() * buckets + 1) / 2; }
    uint64_t words() const { return scatteredSunWord() + texels() * buckets; }
};

struct ImpostorAtlas {
    ImpostorLayout layout;
    glm::vec3 center{0.f};          // the crown's bounding sphere, object space
    float radius = 0.f;
    float lightAzimuth = 0.f;       // bucket 0: light 0's azimuth toward the light (radians)
    float leafTransmitted = 0.f;    // e^{-s_i} e^{-s_o} of the asset's leaves (Eq. 6)
    glm::vec3 leafTransmission{0.f};  // the physical leaf's T / C of the asset's leaves (docs/lighting.md "The leaf")
    std::vector<uint32_t> words;    // ImpostorLayout::words()
};

// Direction from the crown toward the eye of view v (impostor_common.glsl, impostorViewDirection).
glm::vec3 impostorViewDirection(uint32_t view, const ImpostorLayout& layout);

// The asset's foliage primitive alone, in its own frame (no instance set, no trunk, no ground), its
// leaves renumbered from 1: the scene an atlas is rendered from.
scene::Scene impostorAssetScene(const scene::Scene& scene, uint32_t foliagePrimitive);

// Renders the atlas of `asset` (impostorAssetScene) with the lighting of `settings` (terms, model,
// ambient, light map encoding; light 0 directional). `out->leafTransmission` is read: the T the
// impostor shades with, which the stored scattered sun is measured beyond. False with `error` on failure.
bool bakeImpostorAtlas(host::VulkanHost& host, const scene::Scene& asset, const RenderSettings& settings,
                       const ImpostorLayout& layout, ImpostorAtlas* out, std::string* error);

}  // namespace canopy::render
