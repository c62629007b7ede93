// Independent CPU path tracer of the complete picture (issue 23 item 2; tests and measurement tools
// only, no module code): the light that really arrives at the camera through the same scene, with
// full multiple scattering, to measure Canopy's shading against (docs/picture.md).
//
// The scene is LightCasters' triangles (its BVH, nearest hit, alpha-mask holes: a hole lets the ray
// go straight on). Every triangle (by Triangle::index) is a PathSurface:
//   * a thin two-sided leaf: per unit irradiance each side reflects R / pi and transmits T / pi of
//     radiance (diffuse reflection R on the side the light comes from, diffuse transmission T to the
//     other side), whichever side the light arrives at;
//   * an opaque Lambert surface (ground, bark): T = 0, reflection R on the side it is seen from;
//   * emission (tests only: the furnace), the same radiance from both sides.
// A PathTint, when given, multiplies R and T at each hit (a base-colour texture, vertex colours:
// what varies over a triangle); the surface's R and T are then the material's constant factors.
// Lights: a directional sun of irradiance E on a surface facing it (E = pi * Canopy's light colour,
// since Canopy shades a lit Lambert surface albedo * colour * cos), sampled by next-event estimation
// at every scattering event; a uniform sky of radiance L_sky (Canopy's constant ambient colour)
// reached by paths that escape. The two are separate passes (the sum is the picture): a pass with
// both is far noisier on sunlit pixels.
//
// Depth: a path carries at most maxDepth scattering events (the sun's NEE at event k counts k
// events, the sky after k events is k); Russian roulette from event rouletteFrom on. Deterministic
// per seed, whatever the thread count: every pixel draws from its own generator.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <vector>

#include "light_transmittance.h"

namespace canopy::reference {

struct PathSurface {
    glm::dvec3 reflectance{0.0};    // R: diffuse, back to the side the light came from
    glm::dvec3 transmittance{0.0};  // T: diffuse, through to the other side; 0 = opaque
    glm::dvec3 emission{0.0};       // radiance emitted from each side (counted in the sky pass)
};

struct PathLights {
    glm::dvec3 sunDirection{0.0, -1.0, 0.0};  // the way the sun's light travels
    glm::dvec3 sunIrradiance{0.0};            // on a surface facing the sun
    glm::dvec3 skyRadiance{0.0};              // uniform over the whole sphere of directions
};

// The factor R and T are multiplied by at a hit: triangle (Triangle::index) and the barycentrics u, v
// of its second and third corners (Hit::u, Hit::v). Not applied to the emission.
using PathTint = std::function<glm::dvec3(uint32_t triangle, double u, double v)>;

// The shading normal at a hit (the mesh's NORMAL interpolated at u, v; either orientation, any
// length; zero: none). Null: every hit uses its triangle's geometric normal, the physical thin leaf.
// When given, the lobes and the sun's cosine turn with it, as renderers that honour NORMAL do (and
// as Canopy's renderer does): the side a path arrives on is the side of the shading normal it came
// from. A sampled direction on the wrong side of the triangle's own plane for its lobe (reflected
// through the surface, or transmitted back out of it) is absorbed, so bent normals never let light
// through an opaque surface.
using PathShadingNormal = std::function<glm::dvec3(uint32_t triangle, double u, double v)>;

// Sun: the sun's light only (NEE). Sky: the sky's light and the surfaces' emission.
enum class PathPass { Sun, Sky };

struct PathSettings {
    uint32_t maxDepth = 12;      // scattering events on a path
    uint32_t rouletteFrom = 5;   // Russian roulette on the events from this one on
    double selfDistance = 1e-6;  // hits nearer than this to a path vertex are its own surface
};

// A small, fast generator (splitmix64): what the tracer draws its uniform numbers from.
class PathRandom {
public:
    explicit PathRandom(uint64_t seed) : state_(seed) {}
    uint64_t next();
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)

private:
    uint64_t state_;
};

class PathTracer {
public:
    // `surfaces[i]` is what the triangle with Triangle::index i is; `geometry` must outlive the tracer.
    // `tint` (optional) varies R and T over the triangles; `shadingNormal` (optional) bends the lobes.
    PathTracer(const LightCasters& geometry, std::vector<PathSurface> surfaces, const PathLights& lights,
               const PathSettings& settings, PathTint tint = nullptr, PathShadingNormal shadingNormal = nullptr);

    // One sample of the radiance arriving at `origin` along -`direction` (the ray travels along
    // `direction`, unit), in one pass.
    glm::dvec3 sample(const glm::dvec3& origin, const glm::dvec3& direction, PathPass pass, PathRandom& random) const;
    const PathSettings& settings() const { return settings_; }

private:
    glm::dvec3 sunAt(const glm::dvec3& point, const glm::dvec3& facing, const glm::dvec3& planeFacing, const PathSurface& surface) const;
    PathSurface surfaceAt(const Hit& hit) const;  // the triangle's surface, tinted at the hit
    glm::dvec3 lobeNormalAt(const Hit& hit) const;  // the shading normal at the hit, else the geometric one

    const LightCasters& geometry_;
    std::vector<PathSurface> surfaces_;
    std::vector<glm::dvec3> normals_;  // unit geometric normal per Triangle::index
    PathLights lights_;
    PathSettings settings_;
    PathTint tint_;
    PathShadingNormal shadingNormal_;
};

// A pinhole camera as the sample renderer's (samples/renderer/camera.h): look-at, vertical field of
// view, aspect width / height, row 0 at the top; one ray through each pixel's centre.
struct PathCamera {
    glm::dvec3 position{0.0}, target{0.0, 0.0, -1.0}, up{0.0, 1.0, 0.0};
    double fovYDegrees = 40.0;
    uint32_t width = 1, height = 1;
    // Unit direction of the ray through the centre of pixel (x, y).
    glm::dvec3 rayThrough(uint32_t x, uint32_t y) const;
};

// The mean of `samples` samples per pixel, row-major, rows spread over `threads` std::threads.
std::vector<glm::dvec3> renderPass(const PathTracer& tracer, const PathCamera& camera, PathPass pass, uint32_t samples,
                                   uint64_t seed, uint32_t threads);

}  // namespace canopy::reference
