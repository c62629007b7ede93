// Wind weights from the tree's geometry, and the scene posed on the CPU (canopy/scene_wind.h).
#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <algorithm>
#include <cmath>

namespace canopy::scene {

namespace {

constexpr double kTwoPi = 6.283185307179586;

bool isTree(const Primitive& p, bool occludersOnly) {
    return p.surface == SurfaceClass::Occluder || (!occludersOnly && p.surface == SurfaceClass::Foliage);
}

// The root (lowest occluder point, centred on the trunk base) and the tree's height.
void findRoot(const Scene& scene, glm::vec3* root, float* height) {
    bool haveOccluders = false;
    for (const Primitive& p : scene.primitives) haveOccluders |= p.surface == SurfaceClass::Occluder && !p.positions.empty();
    double lowest = INFINITY, highest = -INFINITY;
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    for (const Primitive& p : scene.primitives) {
        if (!isTree(p, false)) continue;
        for (const glm::vec3& v : p.positions) {
            highest = std::max(highest, double(v.y));
            if (isTree(p, haveOccluders)) lowest = std::min(lowest, double(v.y));
            if (p.surface == SurfaceClass::Foliage) lo = glm::min(lo, glm::dvec2(v.x, v.z)), hi = glm::max(hi, glm::dvec2(v.x, v.z));
        }
    }
    if (!std::isfinite(lowest) || !std::isfinite(highest)) {
        *root = glm::vec3(0.f);
        *height = 1.f;
        return;
    }
    const double h = std::max(highest - lowest, 1e-6);
    glm::dvec2 centre = std::isfinite(lo.x) ? 0.5 * (lo + hi) : glm::dvec2(0.0);
    if (haveOccluders) {
        // The middle of the trunk base's extent (a mean would lean towards duplicated seam vertices).
        glm::dvec2 baseLo(INFINITY), baseHi(-INFINITY);
        for (const Primitive& p : scene.primitives) {
            if (p.surface != SurfaceClass::Occluder) continue;
            for (const glm::vec3& v : p.positions)
                if (double(v.y) <= lowest + 0.02 * h)
                    baseLo = glm::min(baseLo, glm::dvec2(v.x, v.z)), baseHi = glm::max(baseHi, glm::dvec2(v.x, v.z));
        }
        if (baseLo.x <= baseHi.x) centre = 0.5 * (baseLo + baseHi);
    }
    *root = glm::vec3(float(centre.x), float(lowest), float(centre.y));
    *height = float(h);
}

float radial(const glm::vec3& p, const glm::vec3& root) { return std::hypot(p.x - root.x, p.z - root.z); }

float azimuthPhase(const glm::vec3& p, const glm::vec3& root) {
    const double a = std::atan2(double(p.z - root.z), double(p.x - root.x)) / kTwoPi + 0.5;
    const float phase = float(a - std::floor(a));
    return phase < 1.f ? phase : 0.f;
}

// A phase in [0, 1) per leaf id (an integer hash: the same everywhere).
float leafPhase(uint32_t id) {
    uint32_t x = id * 0x9E3779B9u;
    x ^= x >> 16;
    x *= 0x85EBCA6Bu;
    x ^= x >> 13;
    return float(x >> 8) * (1.0f / 16777216.0f);
}

// The trunk and branch part of a vertex at `p` (its own for wood, its leaf's pivot for leaves).
layout::WindVertex woodVertex(const glm::vec3& p, const glm::vec3& root, float height) {
    const float h = std::max(p.y - root.y, 0.f);
    layout::WindVertex w{};
    w.pivot = glm::vec4(p, 0.f);
    w.weights = glm::vec4(h * h / height, radial(p, root), azimuthPhase(p, root), 0.f);
    return w;
}

// Each leaf's pivot: its vertex nearest the trunk axis (the first such vertex on a tie).
std::vector<glm::vec3> leafPivots(const Scene& scene, const glm::vec3& root) {
    std::vector<glm::vec3> pivot(scene.leaves.size(), glm::vec3(0.f));
    std::vector<float> best(scene.leaves.size(), INFINITY);
    for (const Primitive& p : scene.primitives) {
        if (p.surface != SurfaceClass::Foliage || p.leafIds.size() != p.positions.size()) continue;
        for (size_t v = 0; v < p.positions.size(); ++v) {
            const uint32_t id = p.leafIds[v];
            if (id == 0 || id > pivot.size()) continue;
            const float r = radial(p.positions[v], root);
            if (r < best[id - 1]) best[id - 1] = r, pivot[id - 1] = p.positions[v];
        }
    }
    return pivot;
}

}  // namespace

SceneWind computeWindWeights(const Scene& scene) {
    SceneWind out;
    findRoot(scene, &out.root, &out.height);
    const std::vector<glm::vec3> pivots = leafPivots(scene, out.root);
    out.primitives.resize(scene.primitives.size());
    for (size_t pi = 0; pi < scene.primitives.size(); ++pi) {
        const Primitive& p = scene.primitives[pi];
        std::vector<layout::WindVertex>& w = out.primitives[pi];
        w.assign(p.positions.size(), layout::WindVertex{});
        for (size_t v = 0; v < p.positions.size(); ++v) {
            w[v].pivot = glm::vec4(p.positions[v], 0.f);  // receivers: zero weights, never moved
            if (!isTree(p, false)) continue;
            const uint32_t id = p.surface == SurfaceClass::Foliage && v < p.leafIds.size() ? p.leafIds[v] : 0u;
            if (id == 0 || id > pivots.size()) {
                w[v] = woodVertex(p.positions[v], out.root, out.height);
                continue;
            }
            w[v] = woodVertex(pivots[id - 1], out.root, out.height);
            w[v].pivot.w = 1.f;
            w[v].weights.w = leafPhase(id);
        }
    }
    return out;
}

void attachWind(CanopyGeometry& geometry, const Scene& scene, const SceneWind& wind) {
    geometry.wind.assign(geometry.positions.size() / 3 * 8, 0.f);
    for (size_t pi = 0; pi < scene.primitives.size() && pi < wind.primitives.size(); ++pi) {
        const uint32_t first = pi < geometry.primitiveFirstVertex.size() ? geometry.primitiveFirstVertex[pi] : kNoMask;
        if (first == kNoMask) continue;
        const std::vector<layout::WindVertex>& w = wind.primitives[pi];
        for (size_t v = 0; v < w.size() && 8 * (first + v + 1) <= geometry.wind.size(); ++v) {
            float* out = geometry.wind.data() + 8 * (first + v);
            for (int k = 0; k < 4; ++k) out[k] = w[v].pivot[k], out[4 + k] = w[v].weights[k];
        }
    }
}

void posePositions(std::vector<glm::vec3>& positions, const std::vector<layout::WindVertex>& weights, const WindDesc& desc) {
    const layout::WindFrame frame = wind::frameBlock(desc);
    // World space: the identity rows, as the single-tree light pass and the renderer draw it.
    const glm::vec3 direction = wind::objectDirection(glm::vec4(1, 0, 0, 0), glm::vec4(0, 1, 0, 0), glm::vec4(0, 0, 1, 0),
                                                      glm::vec3(frame.direction));
    for (size_t v = 0; v < positions.size() && v < weights.size(); ++v)
        positions[v] = wind::pose(positions[v], weights[v].pivot, weights[v].weights, direction, frame.direction.w, frame.phases);
}

Scene poseScene(const Scene& scene, const SceneWind& weights, const WindDesc& desc) {
    Scene posed = scene;
    for (size_t pi = 0; pi < posed.primitives.size() && pi < weights.primitives.size(); ++pi)
        posePositions(posed.primitives[pi].positions, weights.primitives[pi], desc);
    return posed;
}

}  // namespace canopy::scene
