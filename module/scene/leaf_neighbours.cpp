// Per-side neighbour lists by ray casting against the bake set (canopy/leaf_neighbours.h), and the
// Jacobi sweeps of the leaf-to-leaf light over them.
#include <canopy/leaf_neighbours.h>

#include "fixed_hash.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace canopy::scene {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct GridTriangle {
    glm::dvec3 a, edge1, edge2;
    uint32_t leaf = 0;        // leaf id; 0 = an occluder or a receiver (the ground)
    glm::vec3 albedo{1.f};    // its material's base colour factor
};

// A uniform grid of triangle references over the bake set's box: each ray walks only the cells it crosses.
class TriangleGrid {
public:
    TriangleGrid() = default;
    explicit TriangleGrid(std::vector<GridTriangle> triangles);
    // The nearest hit along origin + t dir (t > 0) of a triangle whose leaf `stops` accepts, and its t;
    // false (and *hit null) when the ray leaves the box first.
    template <class Stops>
    bool nearest(const glm::dvec3& origin, const glm::dvec3& dir, const Stops& stops, const GridTriangle** hit, double* distance) const;

private:
    bool cellOf(const glm::dvec3& p, glm::ivec3* cell) const;
    std::vector<GridTriangle> triangles_;
    glm::dvec3 lo_{0.0}, hi_{0.0}, cellSize_{1.0};
    glm::ivec3 dims_{1};
    std::vector<uint32_t> cellFirst_, cellTriangles_;
};

TriangleGrid::TriangleGrid(std::vector<GridTriangle> triangles) : triangles_(std::move(triangles)) {
    if (triangles_.empty()) return;
    lo_ = glm::dvec3(std::numeric_limits<double>::max());
    hi_ = -lo_;
    for (const GridTriangle& t : triangles_)
        for (const glm::dvec3& p : {t.a, t.a + t.edge1, t.a + t.edge2}) lo_ = glm::min(lo_, p), hi_ = glm::max(hi_, p);
    const glm::dvec3 extent = glm::max(hi_ - lo_, glm::dvec3(1e-6 * std::max(1.0, glm::length(hi_ - lo_))));
    lo_ -= 1e-4 * extent;
    hi_ = lo_ + extent * 1.0002;
    // About two triangles per cell, at most 128 per axis.
    const double cell = std::cbrt(extent.x * extent.y * extent.z * 2.0 / double(triangles_.size()));
    for (int a = 0; a < 3; ++a) dims_[a] = std::clamp(int(std::ceil((hi_[a] - lo_[a]) / cell)), 1, 128);
    cellSize_ = (hi_ - lo_) / glm::dvec3(dims_);
    const size_t cells = size_t(dims_.x) * size_t(dims_.y) * size_t(dims_.z);
    std::vector<uint32_t> count(cells + 1, 0);
    // Two passes over the triangles' cell boxes: count, then fill.
    for (int pass = 0; pass < 2; ++pass) {
        for (uint32_t i = 0; i < triangles_.size(); ++i) {
            const GridTriangle& t = triangles_[i];
            const glm::dvec3 tlo = glm::min(t.a, glm::min(t.a + t.edge1, t.a + t.edge2));
            const glm::dvec3 thi = glm::max(t.a, glm::max(t.a + t.edge1, t.a + t.edge2));
            const glm::ivec3 c0 = glm::clamp(glm::ivec3(glm::floor((tlo - lo_) / cellSize_)), glm::ivec3(0), dims_ - 1);
            const glm::ivec3 c1 = glm::clamp(glm::ivec3(glm::floor((thi - lo_) / cellSize_)), glm::ivec3(0), dims_ - 1);
            for (int z = c0.z; z <= c1.z; ++z)
                for (int y = c0.y; y <= c1.y; ++y)
                    for (int x = c0.x; x <= c1.x; ++x) {
                        const size_t c = (size_t(z) * size_t(dims_.y) + size_t(y)) * size_t(dims_.x) + size_t(x);
                        if (pass == 0) ++count[c + 1];
                        else cellTriangles_[cellFirst_[c] + count[c]++] = i;
                    }
        }
        if (pass == 0) {
            for (size_t c = 0; c < cells; ++c) count[c + 1] += count[c];
            cellFirst_ = count;
            cellTriangles_.resize(count[cells]);
            std::fill(count.begin(), count.end(), 0u);
        }
    }
}

bool TriangleGrid::cellOf(const glm::dvec3& p, glm::ivec3* cell) const {
    *cell = glm::clamp(glm::ivec3(glm::floor((p - lo_) / cellSize_)), glm::ivec3(0), dims_ - 1);
    return true;
}

// Moller-Trumbore: the distance along the ray, or a negative value for no hit.
double rayTriangle(const glm::dvec3& origin, const glm::dvec3& dir, const GridTriangle& t) {
    const glm::dvec3 p = glm::cross(dir, t.edge2);
    const double det = glm::dot(t.edge1, p);
    if (std::abs(det) < 1e-300) return -1.0;
    const double inv = 1.0 / det;
    const glm::dvec3 s = origin - t.a;
    const double u = glm::dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    const glm::dvec3 q = glm::cross(s, t.edge1);
    const double v = glm::dot(dir, q) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    return glm::dot(t.edge2, q) * inv;
}

template <class Stops>
bool TriangleGrid::nearest(const glm::dvec3& origin, const glm::dvec3& dir, const Stops& stops, const GridTriangle** hit,
                           double* distance) const {
    *hit = nullptr;
    if (triangles_.empty()) return false;
    // Clip the ray to the box (slabs), then walk the cells (Amanatides & Woo's 3-D DDA).
    double tEnter = 0.0, tExit = std::numeric_limits<double>::max();
    for (int a = 0; a < 3; ++a) {
        if (std::abs(dir[a]) < 1e-300) {
            if (origin[a] < lo_[a] || origin[a] > hi_[a]) return false;
            continue;
        }
        double t0 = (lo_[a] - origin[a]) / dir[a], t1 = (hi_[a] - origin[a]) / dir[a];
        if (t0 > t1) std::swap(t0, t1);
        tEnter = std::max(tEnter, t0);
        tExit = std::min(tExit, t1);
    }
    if (tEnter > tExit) return false;
    glm::ivec3 cell;
    cellOf(origin + dir * tEnter, &cell);
    glm::ivec3 step;
    glm::dvec3 tNext, tDelta;
    for (int a = 0; a < 3; ++a) {
        step[a] = dir[a] > 0.0 ? 1 : -1;
        const double boundary = lo_[a] + (cell[a] + (dir[a] > 0.0 ? 1 : 0)) * cellSize_[a];
        tNext[a] = std::abs(dir[a]) < 1e-300 ? std::numeric_limits<double>::max() : (boundary - origin[a]) / dir[a];
        tDelta[a] = std::abs(dir[a]) < 1e-300 ? std::numeric_limits<double>::max() : cellSize_[a] / std::abs(dir[a]);
    }
    double& best = *distance;
    best = std::numeric_limits<double>::max();
    while (true) {
        const size_t c = (size_t(cell.z) * size_t(dims_.y) + size_t(cell.y)) * size_t(dims_.x) + size_t(cell.x);
        for (uint32_t k = cellFirst_[c]; k < cellFirst_[c + 1]; ++k) {
            const GridTriangle& t = triangles_[cellTriangles_[k]];
            const double d = rayTriangle(origin, dir, t);
            if (d > 0.0 && d < best && stops(t.leaf)) best = d, *hit = &t;
        }
        const int axis = tNext.x < tNext.y ? (tNext.x < tNext.z ? 0 : 2) : (tNext.y < tNext.z ? 1 : 2);
        // A hit inside this cell is the nearest: every later cell lies beyond the cell's far face.
        if (*hit && best <= tNext[axis]) return true;
        if (tNext[axis] > tExit) return *hit != nullptr;
        cell[axis] += step[axis];
        if (cell[axis] < 0 || cell[axis] >= dims_[axis]) return *hit != nullptr;
        tNext[axis] += tDelta[axis];
    }
}

// One leaf's triangles (for points on it) and its front's direction.
struct LeafShape {
    std::vector<GridTriangle> triangles;
    std::vector<double> cumulativeArea;
    glm::dvec3 normal{0.0};   // unit vector area; zero for a leaf without area
};

// The crown's triangles (leaves and wood) in `crown`, the receivers' (the ground) in `receivers`: two
// grids, so that a ground far wider than the crown does not coarsen the crown's cells.
void collectTriangles(const Scene& scene, std::vector<LeafShape>* leaves, std::vector<GridTriangle>* crown,
                      std::vector<GridTriangle>* receivers) {
    leaves->assign(scene.leaves.size(), LeafShape{});
    std::vector<glm::dvec3> vectorArea(scene.leaves.size(), glm::dvec3(0.0));
    for (const Primitive& prim : scene.primitives) {
        const bool foliage = prim.surface == SurfaceClass::Foliage && prim.leafIds.size() == prim.positions.size();
        const int material = prim.material;
        const glm::vec3 albedo = material >= 0 && size_t(material) < scene.materials.size()
                                     ? glm::vec3(scene.materials[size_t(material)].baseColor)
                                     : glm::vec3(1.f);
        for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
            const uint32_t i0 = prim.indices[t], i1 = prim.indices[t + 1], i2 = prim.indices[t + 2];
            if (i0 >= prim.positions.size() || i1 >= prim.positions.size() || i2 >= prim.positions.size()) continue;
            const uint32_t leaf = foliage ? prim.leafIds[i0] : 0;
            if (foliage && (leaf == 0 || leaf > scene.leaves.size())) continue;
            const glm::dvec3 a(prim.positions[i0]), b(prim.positions[i1]), c(prim.positions[i2]);
            const GridTriangle triangle{a, b - a, c - a, leaf, albedo};
            const glm::dvec3 cross = glm::cross(triangle.edge1, triangle.edge2);
            if (!(glm::dot(cross, cross) > 0.0) || !std::isfinite(glm::dot(cross, cross))) continue;
            (prim.surface == SurfaceClass::Receiver ? receivers : crown)->push_back(triangle);
            if (leaf == 0) continue;
            LeafShape& shape = (*leaves)[leaf - 1];
            shape.triangles.push_back(triangle);
            const double area = 0.5 * glm::length(cross);
            shape.cumulativeArea.push_back(area + (shape.cumulativeArea.empty() ? 0.0 : shape.cumulativeArea.back()));
            vectorArea[leaf - 1] += 0.5 * cross;
        }
    }
    for (size_t l = 0; l < leaves->size(); ++l) {
        const double length = glm::length(vectorArea[l]);
        if (length > 0.0 && std::isfinite(length)) (*leaves)[l].normal = vectorArea[l] / length;
    }
}

// The bake set ready for rays: its leaves' shapes, the crown's and the receivers' grids, and the
// offset a ray starts above its leaf (a millionth of the crown's size, against self-intersection).
struct BakeSetRays {
    std::vector<LeafShape> shapes;
    double offset = 0.0;
    TriangleGrid crown, receivers;
};
BakeSetRays raysOf(const Scene& scene) {
    BakeSetRays set;
    std::vector<GridTriangle> crown, receivers;
    collectTriangles(scene, &set.shapes, &crown, &receivers);
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi = -lo;
    for (const GridTriangle& t : crown) lo = glm::min(lo, t.a), hi = glm::max(hi, t.a);
    set.offset = crown.empty() ? 0.0 : 1e-6 * glm::length(hi - lo);
    set.crown = TriangleGrid(std::move(crown));
    set.receivers = TriangleGrid(std::move(receivers));
    return set;
}

// A fixed point set in [0, 1)^5: the additive recurrence of the generalised golden ratio (Roberts'
// R_d sequence), rotated per side by a hash, so each side's rays are spread evenly and reproducibly.
std::array<double, 5> sequencePoint(uint32_t index, const std::array<double, 5>& rotation) {
    constexpr double phi5 = 1.1673039782614187;   // the positive root of x^6 = x + 1
    std::array<double, 5> u{};
    double alpha = 1.0;
    for (int d = 0; d < 5; ++d) {
        alpha /= phi5;
        const double x = rotation[size_t(d)] + alpha * (double(index) + 0.5);
        u[size_t(d)] = x - std::floor(x);
    }
    return u;
}

double unitHash(uint32_t a, uint32_t b) { return double(fixedHash(a * 0x9e3779b9U ^ fixedHash(b))) / 4294967296.0; }

// Whether a ray from `leaf` stops at a triangle of `hitLeaf` (0: wood or ground, always): never at its
// own leaf; at another with the mask's coverage, one draw per ray and leaf (`salt` keeps the bake's
// and the sun's rays apart).
bool rayStops(uint32_t leaf, uint32_t hitLeaf, std::span<const double> coverage, uint32_t rayId, uint32_t salt) {
    if (hitLeaf == 0) return true;
    if (hitLeaf == leaf) return false;
    const double c = hitLeaf - 1 < coverage.size() ? coverage[hitLeaf - 1] : 1.0;
    return c >= 1.0 || unitHash(rayId ^ salt, hitLeaf) < c;
}

// A point on the leaf, area-uniform: u0 picks the triangle, (u1, u2) the point in it.
glm::dvec3 pointOnLeaf(const LeafShape& shape, double u0, double u1, double u2) {
    const double target = u0 * shape.cumulativeArea.back();
    const size_t t = size_t(std::lower_bound(shape.cumulativeArea.begin(), shape.cumulativeArea.end(), target) -
                            shape.cumulativeArea.begin());
    const GridTriangle& tri = shape.triangles[std::min(t, shape.triangles.size() - 1)];
    if (u1 + u2 > 1.0) u1 = 1.0 - u1, u2 = 1.0 - u2;
    return tri.a + u1 * tri.edge1 + u2 * tri.edge2;
}

// A cosine-distributed direction about n.
glm::dvec3 cosineDirection(const glm::dvec3& n, double u1, double u2) {
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 t = glm::normalize(glm::cross(helper, n)), b = glm::cross(n, t);
    const double r = std::sqrt(u1), phi = 2.0 * kPi * u2;
    return glm::normalize(r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1.0 - u1)) * n);
}

// Side s's hits, counted per neighbour side; the strongest K kept, scaled to the leaf-hit total.
void keepStrongest(std::vector<std::pair<uint32_t, uint32_t>>& seen, uint32_t maxNeighbours, double rayWeight,
                   std::vector<NeighbourEntry>* entries, float* leafShare) {
    std::sort(seen.begin(), seen.end());
    std::vector<NeighbourEntry> merged;
    for (size_t i = 0; i < seen.size();) {
        size_t j = i;
        while (j < seen.size() && seen[j].first == seen[i].first) ++j;
        merged.push_back({seen[i].first, float(double(j - i) * rayWeight)});
        i = j;
    }
    const double total = double(seen.size()) * rayWeight;
    std::stable_sort(merged.begin(), merged.end(), [](const NeighbourEntry& a, const NeighbourEntry& b) { return a.weight > b.weight; });
    if (merged.size() > maxNeighbours) merged.resize(maxNeighbours);
    double kept = 0.0;
    for (const NeighbourEntry& e : merged) kept += e.weight;
    for (NeighbourEntry& e : merged) e.weight = float(e.weight * total / kept);
    entries->insert(entries->end(), merged.begin(), merged.end());
    *leafShare = float(total);
}

}  // namespace

LeafNeighbourLists leafNeighbourLists(const Scene& scene, std::span<const double> coverage, const LeafNeighbourSettings& settings) {
    const BakeSetRays set = raysOf(scene);
    const std::vector<LeafShape>& shapes = set.shapes;
    const TriangleGrid &crown = set.crown, &receivers = set.receivers;
    const double offset = set.offset;
    const uint32_t rays = std::max(settings.raysPerSide, 1u), maxNeighbours = std::max(settings.maxNeighbours, 1u);
    const double rayWeight = 1.0 / double(rays);
    LeafNeighbourLists lists;
    const size_t sides = 2 * shapes.size();
    lists.sky.assign(sides, 0.f);
    lists.leafShare.assign(sides, 0.f);
    lists.surfaceAlbedo.assign(sides, glm::vec3(0.f));
    lists.first.assign(sides + 1, 0u);
    lists.surfaceFirst.assign(sides + 1, 0u);
    lists.rayWeight = float(rayWeight);
    std::vector<std::pair<uint32_t, uint32_t>> seen;   // (neighbour side, ray)
    for (size_t s = 0; s < sides; ++s) {
        lists.first[s] = uint32_t(lists.entries.size());
        lists.surfaceFirst[s] = uint32_t(lists.surfaceHits.size());
        const uint32_t leaf = uint32_t(s / 2) + 1;
        const LeafShape& shape = shapes[leaf - 1];
        if (shape.triangles.empty() || glm::dot(shape.normal, shape.normal) == 0.0) continue;
        const glm::dvec3 n = s % 2 == 0 ? shape.normal : -shape.normal;
        std::array<double, 5> rotation{};
        for (uint32_t d = 0; d < 5; ++d) rotation[d] = unitHash(settings.seed * 0x632be5abU + uint32_t(s), d);
        seen.clear();
        uint32_t open = 0;
        glm::vec3 surface(0.f);
        for (uint32_t r = 0; r < rays; ++r) {
            const std::array<double, 5> u = sequencePoint(r, rotation);
            const glm::dvec3 origin = pointOnLeaf(shape, u[0], u[1], u[2]) + offset * n;
            const glm::dvec3 dir = cosineDirection(n, u[3], u[4]);
            const uint32_t rayId = uint32_t(s) * rays + r;
            // A leaf stops the ray with its mask's coverage (the same draw for all its triangles); its own leaf never.
            const auto stops = [&](uint32_t hitLeaf) { return rayStops(leaf, hitLeaf, coverage, rayId, 0x5bd1e995U); };
            const GridTriangle *hit = nullptr, *ground = nullptr;
            double hitDistance = 0.0, groundDistance = 0.0;
            const bool hitCrown = crown.nearest(origin, dir, stops, &hit, &hitDistance);
            if (receivers.nearest(origin, dir, stops, &ground, &groundDistance) && (!hitCrown || groundDistance < hitDistance)) hit = ground;
            if (!hit) {
                ++open;
                continue;
            }
            if (hit->leaf == 0) {   // wood or ground: no neighbour, its albedo's share of the sky light
                surface += hit->albedo;
                const glm::dvec3 faceNormal = glm::normalize(glm::cross(hit->edge1, hit->edge2));
                const glm::dvec3 facing = glm::dot(faceNormal, dir) < 0.0 ? faceNormal : -faceNormal;
                const double distance = hit == ground ? groundDistance : hitDistance;
                lists.surfaceHits.push_back({glm::vec3(origin + distance * dir), glm::vec3(facing), hit->albedo});
                continue;
            }
            const glm::dvec3& hitNormal = shapes[hit->leaf - 1].normal;
            // The ray arrives at the front of the leaf it meets when it travels against that front's direction.
            const uint32_t seenSide = 2 * (hit->leaf - 1) + (glm::dot(dir, hitNormal) < 0.0 ? 0u : 1u);
            seen.push_back({seenSide, r});
        }
        lists.sky[s] = float(double(open) * rayWeight);
        lists.surfaceAlbedo[s] = surface * float(rayWeight);
        keepStrongest(seen, maxNeighbours, rayWeight, &lists.entries, &lists.leafShare[s]);
    }
    lists.first[sides] = uint32_t(lists.entries.size());
    lists.surfaceFirst[sides] = uint32_t(lists.surfaceHits.size());
    return lists;
}

std::vector<glm::dvec3> gatherNeighbourLight(const LeafNeighbourLists& lists, std::span<const BounceLeaf> leaves,
                                             const glm::dvec3& fallbackRadiance, const glm::dvec3& surfaceRadiance,
                                             uint32_t maxSweeps, NeighbourSweeps* report,
                                             std::span<const glm::dvec3> surfaceLight) {
    const size_t sides = std::min(lists.sideCount(), 2 * leaves.size());
    std::vector<glm::dvec3> reflectance(sides), transmittance(sides), source(sides), fixed(sides, glm::dvec3(0.0));
    std::vector<double> scale(sides, 0.0);
    const auto clean = [](double x) { return std::isfinite(x) && x > 0.0 ? x : 0.0; };
    for (size_t s = 0; s < sides; ++s) {
        const BounceSide& side = s % 2 == 0 ? leaves[s / 2].front : leaves[s / 2].back;
        bounceLobes(side, &reflectance[s], &transmittance[s]);
        for (int c = 0; c < 3; ++c) source[s][c] = clean(side.sky[c]);
        const double blocked = 1.0 - std::clamp(clean(side.open), 0.0, 1.0);
        const double rayBlocked = 1.0 - double(lists.sky[s]);
        // The bake's blocked part, split as the rays found it: leaves' share to the entries, the occluders' to nothing.
        if (rayBlocked > 0.0 && (lists.first[s + 1] > lists.first[s] || blocked > 0.0)) {
            scale[s] = blocked / rayBlocked;
            if (s < surfaceLight.size()) fixed[s] = scale[s] * surfaceLight[s];
            else if (s < lists.surfaceAlbedo.size()) fixed[s] = scale[s] * glm::dvec3(lists.surfaceAlbedo[s]) * surfaceRadiance;
        } else {
            fixed[s] = blocked * fallbackRadiance;
        }
    }
    // What side s sends out: R of its irradiance, T of the other side's (s ^ 1).
    // Computed once per side and sweep, not once per entry that names it (a side is in up to K lists).
    std::vector<glm::dvec3> gathered = fixed, next(sides), sent(sides);
    NeighbourSweeps sweeps;
    for (sweeps.sweeps = 0; sweeps.sweeps < maxSweeps;) {
        double change = 0.0, largest = 0.0;
        for (size_t s = 0; s < sides; ++s)
            sent[s] = reflectance[s] * (source[s] + gathered[s]) + transmittance[s ^ 1] * (source[s ^ 1] + gathered[s ^ 1]);
        for (size_t s = 0; s < sides; ++s) {
            glm::dvec3 g = fixed[s];
            for (uint32_t k = lists.first[s]; k < lists.first[s + 1]; ++k)
                if (lists.entries[k].side < sides) g += scale[s] * double(lists.entries[k].weight) * sent[lists.entries[k].side];
            next[s] = g;
            for (int c = 0; c < 3; ++c) change = std::max(change, std::abs(g[c] - gathered[s][c])), largest = std::max(largest, g[c]);
        }
        gathered.swap(next);
        ++sweeps.sweeps;
        sweeps.change = change;
        if (!(change > 1e-9 * largest)) break;
    }
    if (report) *report = sweeps;
    return gathered;
}

}  // namespace canopy::scene

namespace canopy::scene {

namespace {

// Per side, what the wood and the ground its rays met send it under the sun toward unit `l`: per hit its
// albedo x max(0, n.l) x whether one ray from there toward the sun meets no wood and passes every leaf
// (one coverage draw per ray and leaf, as the leaves' own sun), each hit a part rayWeight of the view.
// The deep leaves' undersides need it (with nothing there they came out at 0.63x the path tracer's sun).
std::vector<glm::dvec3> sunOnSurfacesSeen(const BakeSetRays& set, const LeafLightNetwork& network, const glm::dvec3& l) {
    const LeafNeighbourLists& lists = network.lists;
    std::vector<glm::dvec3> light(lists.sideCount(), glm::dvec3(0.0));
    if (lists.surfaceFirst.size() != lists.sideCount() + 1) return light;
    // The hit points are kept in floats: start the shadow ray well clear of the surface it lies on.
    const double clearance = 100.0 * set.offset;
    for (size_t s = 0; s < lists.sideCount(); ++s) {
        glm::dvec3 sum(0.0);
        for (uint32_t k = lists.surfaceFirst[s]; k < lists.surfaceFirst[s + 1]; ++k) {
            const SurfaceHit& hit = lists.surfaceHits[k];
            const double cosine = glm::dot(glm::dvec3(hit.normal), l);
            if (!(cosine > 0.0)) continue;
            const auto stops = [&](uint32_t hitLeaf) { return rayStops(0, hitLeaf, network.coverage, k, 0x27d4eb2fU); };
            const glm::dvec3 origin = glm::dvec3(hit.point) + clearance * glm::dvec3(hit.normal);
            const GridTriangle* blocker = nullptr;
            double distance = 0.0;
            if (set.crown.nearest(origin, l, stops, &blocker, &distance) || set.receivers.nearest(origin, l, stops, &blocker, &distance))
                continue;
            sum += cosine * glm::dvec3(hit.albedo);
        }
        light[s] = double(lists.rayWeight) * sum;
    }
    return light;
}

std::vector<glm::dvec3> neighbourSunOver(const BakeSetRays& set, const LeafLightNetwork& network, const glm::dvec3& toLight,
                                         uint32_t raysPerLeaf) {
    const size_t sides = std::min(network.lists.sideCount(), 2 * network.leaves.size());
    const double length = glm::length(toLight);
    if (!(length > 0.0) || !std::isfinite(length)) return std::vector<glm::dvec3>(sides, glm::dvec3(0.0));
    const glm::dvec3 l = toLight / length;
    const std::vector<LeafShape>& shapes = set.shapes;
    const TriangleGrid& crown = set.crown;
    const double offset = set.offset;
    const uint32_t rays = std::max(raysPerLeaf, 1u);
    // Each side's first scatter: the sun it faces, through the crown's straight gaps.
    std::vector<BounceLeaf> sources(network.leaves.begin(), network.leaves.begin() + std::ptrdiff_t(sides / 2));
    for (size_t leafIndex = 0; leafIndex < sides / 2 && leafIndex < shapes.size(); ++leafIndex) {
        const LeafShape& shape = shapes[leafIndex];
        double lit = 0.0;
        if (!shape.triangles.empty()) {
            std::array<double, 5> rotation{};
            for (uint32_t d = 0; d < 5; ++d) rotation[d] = unitHash(0x2545f491U + uint32_t(leafIndex), d);
            const uint32_t leaf = uint32_t(leafIndex) + 1;
            const glm::dvec3 side = glm::dot(shape.normal, l) >= 0.0 ? shape.normal : -shape.normal;  // the sunward side
            for (uint32_t r = 0; r < rays; ++r) {
                const std::array<double, 5> u = sequencePoint(r, rotation);
                const uint32_t rayId = uint32_t(leafIndex) * rays + r;
                const auto stops = [&](uint32_t hitLeaf) { return rayStops(leaf, hitLeaf, network.coverage, rayId, 0x68e31da4U); };
                const GridTriangle* hit = nullptr;
                double distance = 0.0;
                lit += crown.nearest(pointOnLeaf(shape, u[0], u[1], u[2]) + offset * side, l, stops, &hit, &distance) ? 0.0 : 1.0;
            }
            lit /= double(rays);
        }
        const double cosine = glm::dot(shape.normal, l);
        BounceLeaf& source = sources[leafIndex];
        source.front.sky = glm::dvec3(std::max(cosine, 0.0) * lit);
        source.back.sky = glm::dvec3(std::max(-cosine, 0.0) * lit);
        // Open as the rays found the sky: the whole blocked part goes to what the rays met (scale 1).
        source.front.open = network.lists.sky[2 * leafIndex];
        source.back.open = network.lists.sky[2 * leafIndex + 1];
    }
    const std::vector<glm::dvec3> surfaceSun = sunOnSurfacesSeen(set, network, l);
    return gatherNeighbourLight(network.lists, sources, glm::dvec3(0.0), glm::dvec3(0.0), 500, nullptr, surfaceSun);
}

}  // namespace

std::vector<glm::dvec3> neighbourSun(const Scene& scene, const LeafLightNetwork& network, const glm::dvec3& toLight,
                                     uint32_t raysPerLeaf) {
    return neighbourSunOver(raysOf(scene), network, toLight, raysPerLeaf);
}

struct NeighbourSunCaster::Rays {
    BakeSetRays set;
};

NeighbourSunCaster::NeighbourSunCaster(const Scene& scene, std::shared_ptr<const LeafLightNetwork> network)
    : rays_(std::make_unique<const Rays>(Rays{raysOf(scene)})), network_(std::move(network)) {}

NeighbourSunCaster::~NeighbourSunCaster() = default;

std::vector<glm::dvec3> NeighbourSunCaster::sun(const glm::dvec3& toLight, uint32_t raysPerLeaf) const {
    if (!network_) return {};
    return neighbourSunOver(rays_->set, *network_, toLight, raysPerLeaf);
}

}  // namespace canopy::scene
