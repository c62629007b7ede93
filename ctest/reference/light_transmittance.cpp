#include "light_transmittance.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace canopy::reference {

namespace {

constexpr uint32_t kLeafSize = 8;

glm::dvec3 centroid(const Triangle& t) { return (t.a + t.b + t.c) / 3.0; }

// Slab test of the line origin + t * direction against a box, for t in [tMin, tMax).
bool crossesBox(const glm::dvec3& origin, const glm::dvec3& inverse, const glm::dvec3& lo, const glm::dvec3& hi,
                double tMin, double tMax = std::numeric_limits<double>::infinity()) {
    double t0 = tMin, t1 = tMax;
    for (int k = 0; k < 3; ++k) {
        double a = (lo[k] - origin[k]) * inverse[k], b = (hi[k] - origin[k]) * inverse[k];
        if (std::isnan(a) || std::isnan(b)) {  // parallel to the slab, on its boundary plane
            if (origin[k] < lo[k] || origin[k] > hi[k]) return false;
            continue;
        }
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
        if (t0 > t1) return false;
    }
    return true;
}

}  // namespace

LightCasters::LightCasters(std::vector<Triangle> triangles, std::vector<double> leafTransparency,
                           std::function<bool(uint32_t, const Hit&)> holds)
    : triangles_(std::move(triangles)), leafTransparency_(std::move(leafTransparency)), holds_(std::move(holds)) {
    nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
    if (!triangles_.empty()) build(0, uint32_t(triangles_.size()), 0);
}

uint32_t LightCasters::build(uint32_t first, uint32_t count, int depth) {
    const uint32_t index = uint32_t(nodes_.size());
    nodes_.emplace_back();
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    glm::dvec3 cLo = lo, cHi = hi;
    for (uint32_t i = first; i < first + count; ++i) {
        const Triangle& t = triangles_[i];
        lo = glm::min(lo, glm::min(t.a, glm::min(t.b, t.c)));
        hi = glm::max(hi, glm::max(t.a, glm::max(t.b, t.c)));
        cLo = glm::min(cLo, centroid(t));
        cHi = glm::max(cHi, centroid(t));
    }
    nodes_[index].lo = lo;
    nodes_[index].hi = hi;
    const glm::dvec3 extent = cHi - cLo;
    if (count <= kLeafSize || depth > 48 || !(std::max({extent.x, extent.y, extent.z}) > 0.0)) {
        nodes_[index].first = first;
        nodes_[index].count = count;
        return index;
    }
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    const uint32_t half = count / 2;
    std::nth_element(triangles_.begin() + first, triangles_.begin() + first + half, triangles_.begin() + first + count,
                     [axis](const Triangle& x, const Triangle& y) { return centroid(x)[axis] < centroid(y)[axis]; });
    const uint32_t left = build(first, half, depth + 1);
    const uint32_t right = build(first + half, count - half, depth + 1);
    nodes_[index].left = left;
    nodes_[index].right = right;
    return index;
}

void LightCasters::hits(const glm::dvec3& origin, const glm::dvec3& direction, double minDistance, std::vector<Hit>* out) const {
    out->clear();
    if (nodes_.empty()) return;
    const glm::dvec3 inverse = 1.0 / direction;
    std::vector<uint32_t> stack{0};
    Hit hit;
    while (!stack.empty()) {
        const Node& node = nodes_[stack.back()];
        stack.pop_back();
        if (!crossesBox(origin, inverse, node.lo, node.hi, minDistance)) continue;
        if (node.count == 0) {
            stack.push_back(node.left);
            stack.push_back(node.right);
            continue;
        }
        for (uint32_t i = node.first; i < node.first + node.count; ++i)
            if (intersect(origin, direction, triangles_[i], &hit) && hit.t >= minDistance &&
                (!holds_ || holds_(triangles_[i].index, hit)))
                out->push_back(hit);
    }
}

bool LightCasters::nearest(const glm::dvec3& origin, const glm::dvec3& direction, double minDistance, double maxDistance,
                           Hit* out) const {
    if (nodes_.empty()) return false;
    const glm::dvec3 inverse = 1.0 / direction;
    // A fixed stack: the tree is at most 50 levels deep (build's depth limit), so 2 per level suffice.
    uint32_t stack[128];
    uint32_t size = 0;
    stack[size++] = 0;
    double closest = maxDistance;
    bool found = false;
    Hit hit;
    while (size > 0) {
        const Node& node = nodes_[stack[--size]];
        // Boxes beyond the closest hit so far are skipped: the search narrows as it finds hits.
        if (!crossesBox(origin, inverse, node.lo, node.hi, minDistance, closest)) continue;
        if (node.count == 0) {
            stack[size++] = node.left;
            stack[size++] = node.right;
            continue;
        }
        for (uint32_t i = node.first; i < node.first + node.count; ++i)
            if (intersect(origin, direction, triangles_[i], &hit) && hit.t >= minDistance && hit.t < closest &&
                (!holds_ || holds_(triangles_[i].index, hit))) {
                closest = hit.t;
                *out = hit;
                found = true;
            }
    }
    return found;
}

double LightCasters::transmittanceAlong(const glm::dvec3& point, const glm::dvec3& toLight, double minDistance,
                                        double maxDistance) const {
    std::vector<Hit> found;
    hits(point, toLight, minDistance, &found);
    std::vector<uint32_t> leaves;
    double v = 1.0;
    for (const Hit& h : found) {
        if (h.t >= maxDistance) continue;  // beyond the light
        if (h.leafId == 0) return 0.0;     // wood is opaque
        if (std::find(leaves.begin(), leaves.end(), h.leafId) != leaves.end()) continue;
        leaves.push_back(h.leafId);
        const double alpha = h.leafId <= leafTransparency_.size() ? leafTransparency_[h.leafId - 1] : 0.0;
        v *= std::clamp(alpha, 0.0, 1.0);
    }
    return v;
}

double LightCasters::transmittance(const glm::dvec3& point, const glm::dvec3& lightDirection, double minDistance) const {
    return transmittanceAlong(point, -glm::normalize(lightDirection), minDistance, std::numeric_limits<double>::infinity());
}

double LightCasters::transmittanceFrom(const glm::dvec3& point, const glm::dvec3& lightPosition, double minDistance) const {
    const glm::dvec3 toLight = lightPosition - point;
    const double distance = glm::length(toLight);
    if (!(distance > minDistance)) return 1.0;  // the point is at the light: nothing lies between
    return transmittanceAlong(point, toLight / distance, minDistance, distance);
}

}  // namespace canopy::reference
