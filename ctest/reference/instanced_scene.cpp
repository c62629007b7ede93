#include "instanced_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace canopy::reference {

glm::dvec3 transformPoint(const Transform34& t, const glm::dvec3& p) {
    glm::dvec3 out;
    for (int row = 0; row < 3; ++row)
        out[row] = double(t[4 * row]) * p.x + double(t[4 * row + 1]) * p.y + double(t[4 * row + 2]) * p.z + double(t[4 * row + 3]);
    return out;
}

Transform34 trsTransform(double yaw, const glm::dvec3& scale, const glm::dvec3& translation) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    // Rotation about Y: x' = c x + s z, z' = -s x + c z; then scale the columns.
    const double r[3][3] = {{c, 0, s}, {0, 1, 0}, {-s, 0, c}};
    Transform34 t{};
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) t[4 * row + col] = float(r[row][col] * scale[col]);
        t[4 * row + 3] = float(translation[row]);
    }
    return t;
}

InstancedScene::InstancedScene(const std::vector<float>& objectPositions, const std::vector<uint32_t>& indices,
                               const std::vector<uint32_t>& vertexLeafIds, const std::vector<Transform34>& transforms) {
    const std::vector<Triangle> object = trianglesFrom(objectPositions, indices, vertexLeafIds);
    perInstance_ = object.size();
    world_.reserve(perInstance_ * transforms.size());
    boxes_.reserve(transforms.size());
    for (const Transform34& t : transforms) {
        Box box{glm::dvec3(std::numeric_limits<double>::infinity()), glm::dvec3(-std::numeric_limits<double>::infinity())};
        for (const Triangle& o : object) {
            Triangle w = o;
            w.a = transformPoint(t, o.a);
            w.b = transformPoint(t, o.b);
            w.c = transformPoint(t, o.c);
            for (const glm::dvec3& p : {w.a, w.b, w.c}) {
                box.lo = glm::min(box.lo, p);
                box.hi = glm::max(box.hi, p);
            }
            world_.push_back(w);
        }
        boxes_.push_back(box);
    }
}

std::vector<uint32_t> InstancedScene::candidates(const glm::dvec3& origin, const glm::dvec3& direction, double grow) const {
    std::vector<uint32_t> out;
    for (size_t i = 0; i < boxes_.size(); ++i) {
        // Slab test on the infinite line.
        double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
        bool miss = false;
        for (int k = 0; k < 3 && !miss; ++k) {
            const double lo = boxes_[i].lo[k] - grow, hi = boxes_[i].hi[k] + grow;
            if (std::abs(direction[k]) < 1e-300) {
                miss = origin[k] < lo || origin[k] > hi;
                continue;
            }
            double a = (lo - origin[k]) / direction[k], b = (hi - origin[k]) / direction[k];
            if (a > b) std::swap(a, b);
            t0 = std::max(t0, a);
            t1 = std::min(t1, b);
            miss = t0 > t1;
        }
        if (!miss) out.push_back(uint32_t(i));
    }
    return out;
}

std::vector<Hit> InstancedScene::allHits(const glm::dvec3& origin, const glm::dvec3& direction) const {
    std::vector<Hit> hits;
    Hit h;
    for (uint32_t i : candidates(origin, direction, 0.0))
        for (size_t t = 0; t < perInstance_; ++t)
            if (intersect(origin, direction, world_[i * perInstance_ + t], &h)) {
                h.triangle = uint32_t(i * perInstance_ + t);
                hits.push_back(h);
            }
    std::sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return x.t < y.t; });
    return hits;
}

double transmittance(const InstancedScene& scene, const std::vector<float>& transparency, const glm::dvec3& p,
                     const glm::dvec3& toLight, double skip) {
    double t = 1.0;
    for (const Hit& hit : scene.allHits(p, toLight))
        if (hit.t > skip) t *= double(transparency[hit.leafId - 1]);
    return t;
}

}  // namespace canopy::reference
