#include "path_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace canopy::reference {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The weight a lobe is chosen by: its luminance (Rec. 709), so that the weight R / p stays near 1.
double luminance(const glm::dvec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// A direction about `n` (unit) with density cos / pi: the Lambert lobe's own distribution, so a
// diffuse lobe's weight f cos / pdf is its albedo.
glm::dvec3 cosineDirection(const glm::dvec3& n, PathRandom& random) {
    const glm::dvec3 helper = std::abs(n.x) > 0.9 ? glm::dvec3(0.0, 1.0, 0.0) : glm::dvec3(1.0, 0.0, 0.0);
    const glm::dvec3 t = glm::normalize(glm::cross(helper, n));
    const glm::dvec3 b = glm::cross(n, t);
    const double u1 = random.uniform(), u2 = random.uniform();
    const double r = std::sqrt(u1), phi = 2.0 * kPi * u2;
    return glm::normalize(r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1.0 - u1)) * n);
}

uint64_t mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

}  // namespace

uint64_t PathRandom::next() {
    state_ += 0x9e3779b97f4a7c15ull;
    return mix(state_);
}

PathTracer::PathTracer(const LightCasters& geometry, std::vector<PathSurface> surfaces, const PathLights& lights,
                       const PathSettings& settings, PathTint tint, PathShadingNormal shadingNormal)
    : geometry_(geometry), surfaces_(std::move(surfaces)), lights_(lights), settings_(settings), tint_(std::move(tint)),
      shadingNormal_(std::move(shadingNormal)) {
    lights_.sunDirection = glm::normalize(lights_.sunDirection);
    for (const Triangle& t : geometry_.triangles()) {
        if (t.index >= normals_.size()) normals_.resize(size_t(t.index) + 1, glm::dvec3(0.0, 1.0, 0.0));
        const glm::dvec3 n = glm::cross(t.b - t.a, t.c - t.a);
        if (glm::length(n) > 0.0) normals_[t.index] = glm::normalize(n);
    }
    if (surfaces_.size() < normals_.size()) surfaces_.resize(normals_.size());
}

// The sun's light the surface at `point` scatters back along the path (next-event estimation):
// reflected when the sun is on the side the path arrived from (`facing`, the lobes' normal), transmitted
// otherwise; none when the triangle's own plane (`planeFacing`, on the path's side) puts the sun on the
// other side than the lobe assumes (a bent normal's case, as in sample()).
glm::dvec3 PathTracer::sunAt(const glm::dvec3& point, const glm::dvec3& facing, const glm::dvec3& planeFacing,
                             const PathSurface& surface) const {
    const glm::dvec3 toSun = -lights_.sunDirection;
    const double cosine = glm::dot(facing, toSun);
    const glm::dvec3& lobe = cosine > 0.0 ? surface.reflectance : surface.transmittance;
    if (cosine == 0.0 || lobe == glm::dvec3(0.0) || (glm::dot(planeFacing, toSun) > 0.0) != (cosine > 0.0)) return glm::dvec3(0.0);
    Hit blocker;
    if (geometry_.nearest(point, toSun, settings_.selfDistance, std::numeric_limits<double>::infinity(), &blocker))
        return glm::dvec3(0.0);
    return lobe / kPi * lights_.sunIrradiance * std::abs(cosine);
}

PathSurface PathTracer::surfaceAt(const Hit& hit) const {
    PathSurface surface = surfaces_[hit.triangle];
    if (!tint_) return surface;
    const glm::dvec3 factor = tint_(hit.triangle, hit.u, hit.v);
    surface.reflectance *= factor;
    surface.transmittance *= factor;
    return surface;
}

glm::dvec3 PathTracer::lobeNormalAt(const Hit& hit) const {
    if (!shadingNormal_) return normals_[hit.triangle];
    const glm::dvec3 n = shadingNormal_(hit.triangle, hit.u, hit.v);
    const double length = glm::length(n);
    return length > 0.0 && std::isfinite(length) ? n / length : normals_[hit.triangle];
}

glm::dvec3 PathTracer::sample(const glm::dvec3& origin, const glm::dvec3& direction, PathPass pass, PathRandom& random) const {
    glm::dvec3 radiance(0.0), throughput(1.0), from = origin, along = direction;
    double minDistance = 0.0;  // the camera's ray starts on no surface
    for (uint32_t events = 0;; ++events) {
        Hit hit;
        if (!geometry_.nearest(from, along, minDistance, std::numeric_limits<double>::infinity(), &hit)) {
            if (pass == PathPass::Sky) radiance += throughput * lights_.skyRadiance;
            break;
        }
        const PathSurface surface = surfaceAt(hit);
        if (pass == PathPass::Sky) radiance += throughput * surface.emission;
        if (events == settings_.maxDepth) break;  // no scattering event left
        const glm::dvec3 point = from + hit.t * along;
        const glm::dvec3 normal = lobeNormalAt(hit), plane = normals_[hit.triangle];
        const glm::dvec3 facing = glm::dot(normal, along) < 0.0 ? normal : -normal;  // the side the path came from
        const glm::dvec3 planeFacing = glm::dot(plane, along) < 0.0 ? plane : -plane;
        if (pass == PathPass::Sun) radiance += throughput * sunAt(point, facing, planeFacing, surface);
        // The next direction: reflection or transmission, chosen by their luminance.
        const double r = luminance(surface.reflectance), t = luminance(surface.transmittance);
        if (!(r + t > 0.0)) break;
        const double pReflect = r / (r + t);
        const bool reflected = random.uniform() < pReflect;
        along = cosineDirection(reflected ? facing : -facing, random);
        throughput *= reflected ? surface.reflectance / pReflect : surface.transmittance / (1.0 - pReflect);
        // Only a bent normal can send a lobe's direction to the wrong side of the triangle's plane:
        // absorbed (a reflection leaves on the side it came from, a transmission on the other).
        if (shadingNormal_ && (glm::dot(planeFacing, along) > 0.0) != reflected) break;
        if (events + 1 >= settings_.rouletteFrom) {
            const double survive = std::min(0.95, std::max({throughput.x, throughput.y, throughput.z}));
            if (!(random.uniform() < survive)) break;
            throughput /= survive;
        }
        from = point;
        minDistance = settings_.selfDistance;
    }
    return radiance;
}

glm::dvec3 PathCamera::rayThrough(uint32_t x, uint32_t y) const {
    // glm::lookAt's frame: right = forward x up, the image's up = right x forward (+Y world up in the image).
    const glm::dvec3 forward = glm::normalize(target - position);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, up));
    const glm::dvec3 imageUp = glm::cross(right, forward);
    const double tanHalf = std::tan(0.5 * fovYDegrees * kPi / 180.0);
    const double aspect = double(width) / double(height);
    const double ndcX = (2.0 * (double(x) + 0.5) / double(width) - 1.0) * tanHalf * aspect;
    const double ndcY = (1.0 - 2.0 * (double(y) + 0.5) / double(height)) * tanHalf;
    return glm::normalize(forward + ndcX * right + ndcY * imageUp);
}

std::vector<glm::dvec3> renderPass(const PathTracer& tracer, const PathCamera& camera, PathPass pass, uint32_t samples,
                                   uint64_t seed, uint32_t threads) {
    std::vector<glm::dvec3> image(size_t(camera.width) * camera.height, glm::dvec3(0.0));
    const uint64_t passSeed = mix(seed * 2 + (pass == PathPass::Sky ? 1u : 0u));
    auto rows = [&](uint32_t first, uint32_t step) {
        for (uint32_t y = first; y < camera.height; y += step)
            for (uint32_t x = 0; x < camera.width; ++x) {
                const size_t pixel = size_t(y) * camera.width + x;
                PathRandom random(mix(passSeed ^ mix(pixel + 1)));
                const glm::dvec3 direction = camera.rayThrough(x, y);
                glm::dvec3 sum(0.0);
                for (uint32_t s = 0; s < samples; ++s) sum += tracer.sample(camera.position, direction, pass, random);
                image[pixel] = samples > 0 ? sum / double(samples) : sum;
            }
    };
    const uint32_t count = std::max(1u, threads);
    std::vector<std::thread> workers;
    for (uint32_t t = 1; t < count; ++t) workers.emplace_back(rows, t, count);
    rows(0, count);
    for (std::thread& w : workers) w.join();
    return image;
}

}  // namespace canopy::reference
