#include "peer_scene.h"

#include <canopy/gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "bench_common.h"

namespace canopy::peers {

namespace {

namespace fs = std::filesystem;

fs::path birchPath() {
    const char* dir = std::getenv("CANOPY_ASSETS_DIR");
    return fs::path(dir ? dir : CANOPY_PEERS_ASSETS_DIR) / "birch" / "scene.gltf";
}

bool loadGltf(const fs::path& path, bool birch, scene::Scene* out, std::string* error) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
        *error = path.string() + ": no such file" + (birch ? " (set CANOPY_ASSETS_DIR to the folder holding birch/)" : "");
        return false;
    }
    gltf::LoadOptions options;
    if (gltf::loadScene(path.string(), options, out, error) != Result::Success) return false;
    if (!out->hasFoliage()) {
        *error = path.string() + ": the scene has no foliage (no leaf material or mesh)";
        return false;
    }
    return true;
}

using bench::FixedRandom;

glm::dvec3 vertexOf(const scene::CanopyGeometry& g, uint32_t index) {
    return {g.positions[3 * index], g.positions[3 * index + 1], g.positions[3 * index + 2]};
}

glm::dvec3 pointOn(const scene::CanopyGeometry& g, uint32_t triangle, double u, double v) {
    const glm::dvec3 a = vertexOf(g, g.indices[3 * triangle]), b = vertexOf(g, g.indices[3 * triangle + 1]),
                     c = vertexOf(g, g.indices[3 * triangle + 2]);
    return a + u * (b - a) + v * (c - a);
}

// A triangle's unit face normal ((0, 1, 0) for a degenerate one).
glm::dvec3 normalOf(const scene::CanopyGeometry& g, uint32_t triangle) {
    const glm::dvec3 a = pointOn(g, triangle, 0, 0);
    const glm::dvec3 n = glm::cross(pointOn(g, triangle, 1, 0) - a, pointOn(g, triangle, 0, 1) - a);
    const double length = glm::length(n);
    return length > 0.0 ? n / length : glm::dvec3(0.0, 1.0, 0.0);
}

void addLeafPoints(const PeerScene& s, uint32_t extra, std::vector<SamplePoint>* out) {
    const scene::CanopyGeometry& g = s.foliage;
    std::vector<std::vector<uint32_t>> trianglesOfLeaf(g.leafCount + 1);
    for (uint32_t t = 0; t < g.indices.size() / 3; ++t) {
        const uint32_t leaf = g.leafIds[g.indices[3 * t]];
        if (leaf > 0 && leaf <= g.leafCount) trianglesOfLeaf[leaf].push_back(t);
    }
    FixedRandom random{0x853c49e6748fea9bull};
    constexpr int kRetries = 16;
    for (uint32_t leaf = 1; leaf <= g.leafCount; ++leaf) {
        const auto& tris = trianglesOfLeaf[leaf];
        if (tris.empty()) continue;
        std::vector<double> areas;
        double total = 0;
        glm::dvec3 centroid(0);
        for (uint32_t t : tris) {
            const glm::dvec3 a = pointOn(g, t, 0, 0), b = pointOn(g, t, 1, 0), c = pointOn(g, t, 0, 1);
            const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
            areas.push_back(area);
            total += area;
            centroid += area * (a + b + c) / 3.0;
        }
        if (!(total > 0)) continue;
        const double alpha = g.leafTransparency[leaf - 1];
        // The centroid counts only on the leaf: on a masked leaf, where the triangle holding it keeps it.
        const glm::dvec3 c = centroid / total;
        bool centroidKept = true;
        if (g.maskLayersCount > 0)
            for (uint32_t t : tris) {
                const glm::dvec3 a = pointOn(g, t, 0, 0), e1 = pointOn(g, t, 1, 0) - a, e2 = pointOn(g, t, 0, 1) - a;
                const glm::dvec3 n = glm::cross(e1, e2), d = c - a;
                const double nn = glm::dot(n, n);
                const double u = glm::dot(glm::cross(d, e2), n) / nn, v = glm::dot(glm::cross(e1, d), n) / nn;
                if (u >= -1e-9 && v >= -1e-9 && u + v <= 1 + 1e-9) {
                    centroidKept = maskKeeps(g, t, u, v);
                    break;
                }
            }
        if (centroidKept) out->push_back({c, PointKind::Leaf, leaf, 0, alpha, normalOf(g, tris.front())});
        for (uint32_t k = 0; k < extra; ++k)
            for (int attempt = 0; attempt < kRetries; ++attempt) {
                const uint32_t t = tris[random.pickByArea(areas, total)];
                double u, v;
                random.barycentric(&u, &v);
                if (!maskKeeps(g, t, u, v)) continue;
                out->push_back({pointOn(g, t, u, v), PointKind::Leaf, leaf, 0, alpha, normalOf(g, t)});
                break;
            }
    }
}

void addGroundPoints(const PeerScene& s, const glm::dvec3& light, std::vector<SamplePoint>* out) {
    for (const glm::dvec3& p : bench::groundGrid(s.foliage.positions, light))
        out->push_back({p, PointKind::Ground, 0, 0, s.sceneAlpha});
}

void addWoodPoints(const PeerScene& s, uint32_t count, std::vector<SamplePoint>* out) {
    const size_t triangles = s.wood.size() / 3;
    if (triangles == 0) return;
    std::vector<double> areas(triangles);
    double total = 0;
    for (size_t t = 0; t < triangles; ++t) {
        const glm::dvec3 &a = s.wood[3 * t], &b = s.wood[3 * t + 1], &c = s.wood[3 * t + 2];
        areas[t] = 0.5 * glm::length(glm::cross(b - a, c - a));
        total += areas[t];
    }
    FixedRandom random{0x2545f4914f6cdd1dull};
    for (uint32_t k = 0; k < count; ++k) {
        const size_t t = random.pickByArea(areas, total);
        const glm::dvec3 &a = s.wood[3 * t], &b = s.wood[3 * t + 1], &c = s.wood[3 * t + 2];
        const glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
        double u, v;
        random.barycentric(&u, &v);
        out->push_back({a + u * (b - a) + v * (c - a) + 1e-4 * n, PointKind::Wood, 0, uint32_t(t + 1), s.sceneAlpha});
    }
}

double maskTexel(const scene::CanopyGeometry& g, uint32_t layer, int x, int y) {
    const int w = int(g.maskWidth), h = int(g.maskHeight);
    x = ((x % w) + w) % w;  // repeat, as the light pass's mask sampler
    y = ((y % h) + h) % h;
    return g.maskAlpha[(size_t(layer) * h + size_t(y)) * w + size_t(x)] / 255.0;
}

}  // namespace

// The wood (Occluder primitives other than a ground plane), in the order canopy_lighting_error
// samples it: primitives in order, triangles in order, degenerate ones skipped.
std::vector<glm::dvec3> woodTrianglesOf(const scene::Scene& s) {
    std::vector<glm::dvec3> out;
    for (const scene::Primitive& p : s.primitives) {
        if (p.surface == scene::SurfaceClass::Foliage || p.name == "ground") continue;
        if (p.surface != scene::SurfaceClass::Occluder) continue;
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            const glm::dvec3 a(p.positions[p.indices[t]]), b(p.positions[p.indices[t + 1]]), c(p.positions[p.indices[t + 2]]);
            if (!(0.5 * glm::length(glm::cross(b - a, c - a)) > 0)) continue;
            out.insert(out.end(), {a, b, c});
        }
    }
    return out;
}

bool loadPeerScene(const std::string& which, uint32_t leaves, PeerScene* out, std::string* error) {
    out->name = which;
    if (which == "default") {
        scene::ProceduralTreeParams params;
        if (leaves > 0) params.leafCount = leaves;
        params.ground = false;
        out->scene = scene::makeProceduralTree(params);
    } else if (which == "forest") {
        // A stand of nine trees from three assets, 6 m apart (scene::makeProceduralForest), flattened:
        // every method here fits one map over all of it, so crowns share light rays.
        scene::ProceduralForestParams params;
        params.treeCount = 9;
        params.tree.leafCount = leaves > 0 ? leaves : 2000;
        params.ground = false;
        out->scene = scene::expandInstances(scene::makeProceduralForest(params));
    } else if (which == "birch") {
        if (!loadGltf(birchPath(), true, &out->scene, error)) return false;
    } else if (!loadGltf(which, false, &out->scene, error)) {
        return false;
    }
    out->foliage = scene::buildCanopyGeometry(out->scene, /*includeOccluders*/ false);
    out->wood = woodTrianglesOf(out->scene);
    double sum = 0;
    for (float t : out->foliage.leafTransparency) sum += t;
    out->sceneAlpha = sum / double(std::max<size_t>(out->foliage.leafTransparency.size(), 1));
    return true;
}

bool maskKeeps(const scene::CanopyGeometry& g, uint32_t triangle, double u, double v) {
    const uint32_t i0 = g.indices[3 * triangle], i1 = g.indices[3 * triangle + 1], i2 = g.indices[3 * triangle + 2];
    const uint32_t layer = i0 < g.maskLayers.size() ? g.maskLayers[i0] : kNoMask;
    if (g.maskLayersCount == 0 || layer == kNoMask || layer >= g.maskLayersCount) return true;
    const double w = 1.0 - u - v;
    const double s = w * g.texcoords[2 * i0] + u * g.texcoords[2 * i1] + v * g.texcoords[2 * i2];
    const double t = w * g.texcoords[2 * i0 + 1] + u * g.texcoords[2 * i1 + 1] + v * g.texcoords[2 * i2 + 1];
    const double fx = s * g.maskWidth - 0.5, fy = t * g.maskHeight - 0.5;
    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    const double tx = fx - x0, ty = fy - y0;
    const double top = maskTexel(g, layer, x0, y0) * (1 - tx) + maskTexel(g, layer, x0 + 1, y0) * tx;
    const double bottom = maskTexel(g, layer, x0, y0 + 1) * (1 - tx) + maskTexel(g, layer, x0 + 1, y0 + 1) * tx;
    return top * (1 - ty) + bottom * ty >= g.maskCutoff;
}

PointSet makePoints(const PeerScene& s, const glm::dvec3& lightDirection, uint32_t pointsPerLeaf, uint32_t woodPoints) {
    PointSet set;
    addLeafPoints(s, pointsPerLeaf, &set.points);
    set.leaves = set.points.size();
    addGroundPoints(s, lightDirection, &set.points);
    set.ground = set.points.size() - set.leaves;
    addWoodPoints(s, woodPoints, &set.points);
    set.wood = set.points.size() - set.leaves - set.ground;
    return set;
}

ExactReference::ExactReference(const PeerScene& s) : scene_(s) {
    triangles_ = reference::trianglesFrom(s.foliage.positions, s.foliage.indices, s.foliage.leafIds);
    foliageTriangles_ = triangles_.size();
    for (size_t t = 0; t + 2 < s.wood.size(); t += 3) {
        reference::Triangle tri{s.wood[t], s.wood[t + 1], s.wood[t + 2], 0u, uint32_t(t / 3)};
        triangles_.push_back(tri);
    }
}

// A uniform grid over the plane across the light only narrows the triangles each ray is tested against.
void ExactReference::transmittance(const glm::dvec3& lightDirection, const std::vector<SamplePoint>& points,
                                   std::vector<double>* withWood, std::vector<double>* foliageOnly) const {
    const glm::dvec3 helper = std::abs(lightDirection.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 ax = glm::normalize(glm::cross(helper, lightDirection)), ay = glm::cross(lightDirection, ax);
    auto project = [&](const glm::dvec3& p) { return glm::dvec2(glm::dot(p, ax), glm::dot(p, ay)); };
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    for (const auto& t : triangles_)
        for (const glm::dvec3* p : {&t.a, &t.b, &t.c}) {
            lo = glm::min(lo, project(*p));
            hi = glm::max(hi, project(*p));
        }
    constexpr int kGrid = 160;
    const glm::dvec2 cell = glm::max((hi - lo) / double(kGrid), glm::dvec2(1e-12));
    auto cellOf = [&](double v, int axis) { return std::clamp(int(std::floor((v - lo[axis]) / cell[axis])), 0, kGrid - 1); };
    std::vector<std::vector<uint32_t>> grid(kGrid * kGrid);
    for (uint32_t i = 0; i < triangles_.size(); ++i) {
        const glm::dvec2 a = project(triangles_[i].a), b = project(triangles_[i].b), c = project(triangles_[i].c);
        const glm::dvec2 tlo = glm::min(a, glm::min(b, c)), thi = glm::max(a, glm::max(b, c));
        for (int y = cellOf(tlo.y, 1); y <= cellOf(thi.y, 1); ++y)
            for (int x = cellOf(tlo.x, 0); x <= cellOf(thi.x, 0); ++x) grid[y * kGrid + x].push_back(i);
    }
    const glm::dvec3 towardsLight = -lightDirection;
    const scene::CanopyGeometry& g = scene_.foliage;
    withWood->assign(points.size(), 1.0);
    if (foliageOnly) foliageOnly->assign(points.size(), 1.0);
    std::vector<uint32_t> seen;
    for (size_t k = 0; k < points.size(); ++k) {
        const SamplePoint& p = points[k];
        const glm::dvec2 q = project(p.position);
        seen.clear();
        bool woodHit = false;
        for (uint32_t i : grid[cellOf(q.y, 1) * kGrid + cellOf(q.x, 0)]) {
            const reference::Triangle& tri = triangles_[i];
            const bool isWood = i >= foliageTriangles_;
            if (!isWood && tri.leafId == p.leafId) continue;
            if (isWood && (woodHit || tri.index + 1 == p.woodTriangle)) continue;
            reference::Hit hit;
            if (!reference::intersect(p.position, towardsLight, tri, &hit) || !(hit.t > selfDistance_)) continue;
            if (isWood) {
                woodHit = true;
                continue;
            }
            if (!maskKeeps(g, i, hit.u, hit.v)) continue;
            if (std::find(seen.begin(), seen.end(), tri.leafId) == seen.end()) seen.push_back(tri.leafId);
        }
        double t = 1.0;
        for (uint32_t id : seen) t *= g.leafTransparency[id - 1];
        (*withWood)[k] = woodHit ? 0.0 : t;
        if (foliageOnly) (*foliageOnly)[k] = t;
    }
}

}  // namespace canopy::peers
