#include "ray_cast.h"

#include <algorithm>
#include <cmath>

namespace canopy::reference {

bool intersect(const glm::dvec3& origin, const glm::dvec3& direction, const Triangle& tri, Hit* hit) {
    const glm::dvec3 e1 = tri.b - tri.a;
    const glm::dvec3 e2 = tri.c - tri.a;
    const glm::dvec3 p = glm::cross(direction, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-14) return false;
    const double inv = 1.0 / det;
    const glm::dvec3 s = origin - tri.a;
    const double u = glm::dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) return false;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(direction, q) * inv;
    if (v < 0.0 || u + v > 1.0) return false;
    const double t = glm::dot(e2, q) * inv;
    if (t < 0.0) return false;
    hit->t = t;
    hit->u = u;
    hit->v = v;
    hit->leafId = tri.leafId;
    hit->triangle = tri.index;
    // The geometric normal (e1 x e2) of a counter-clockwise triangle points at the viewer:
    // front-facing when it opposes the ray direction.
    hit->frontFacing = glm::dot(glm::cross(e1, e2), direction) < 0.0;
    return true;
}

std::vector<Hit> allHits(const glm::dvec3& origin, const glm::dvec3& direction, const std::vector<Triangle>& tris) {
    std::vector<Hit> hits;
    Hit h;
    for (const Triangle& tri : tris)
        if (intersect(origin, direction, tri, &h)) hits.push_back(h);
    std::sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return x.t < y.t; });
    return hits;
}

bool nearestHit(const glm::dvec3& origin, const glm::dvec3& direction, const std::vector<Triangle>& tris, Hit* hit) {
    bool found = false;
    Hit h;
    for (const Triangle& tri : tris) {
        if (intersect(origin, direction, tri, &h) && (!found || h.t < hit->t)) {
            *hit = h;
            found = true;
        }
    }
    return found;
}

std::vector<Triangle> trianglesFrom(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                    const std::vector<uint32_t>& vertexLeafIds) {
    std::vector<Triangle> tris;
    tris.reserve(indices.size() / 3);
    auto vertex = [&](uint32_t i) { return glm::dvec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); };
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        Triangle tri;
        tri.a = vertex(indices[t]);
        tri.b = vertex(indices[t + 1]);
        tri.c = vertex(indices[t + 2]);
        tri.leafId = vertexLeafIds.empty() ? 0u : vertexLeafIds[indices[t]];
        tri.index = uint32_t(t / 3);
        tris.push_back(tri);
    }
    return tris;
}

static double pointSegmentDistance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

double distanceToEdge(const glm::dvec3& p, const Triangle& tri) {
    return std::min({pointSegmentDistance(p, tri.a, tri.b), pointSegmentDistance(p, tri.b, tri.c),
                     pointSegmentDistance(p, tri.c, tri.a)});
}

}  // namespace canopy::reference
