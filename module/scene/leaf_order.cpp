// The leaf order of a tree asset for level of detail (canopy/lod.h, docs/lod.md).
//
// Why this order: a level keeps the first k leaves and makes them stand in for all N (grown, their
// count weight scaled by one factor per draw). That is faithful only when the kept leaves sample the
// crown the way all leaves fill it -- as many from each region as its share of the leaves, else the
// per-draw factors brighten sparse regions and darken dense ones -- and without clumps at any k.
// Farthest-point orders spread well but sample space, not leaves (a sparse fringe gets as many as a
// dense core), and cost O(N k). Here, leaf dropping as in leaf-collapse multiresolution foliage:
// the leaves are paired with near neighbours (closest pairs first), one leaf of each pair is dropped
// and the other stands for both; the survivors are paired again, and so on to one leaf. Each round
// halves the leaves everywhere alike (the density is kept, region by region) and drops the closest
// neighbours first (the survivors spread). The order is the survivors' order followed by the leaves
// dropped in the round, each after the other in the rank order of its partner, so that a prefix
// ending inside a round adds partners of a spread subset. Neighbours come from a window along two
// Morton curves (the second shifted by half a cell), sorted once per round: O(N log N).
#include <canopy/lod.h>

#include "fixed_hash.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace canopy::scene {

namespace {

constexpr uint32_t kMortonBits = 21;  // per axis
constexpr uint32_t kWindow = 6;       // neighbours tried along each curve
constexpr uint32_t kNone = 0xFFFFFFFFu;

// Spreads the low 21 bits of v to every third bit.
uint64_t spreadBits(uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
}

// A fixed hash: which leaf of a pair survives, uncorrelated with the file's leaf order.
uint32_t mix(uint32_t v) { return fixedHash(v); }

struct Edge {
    float distance;
    uint32_t a, b;
};

// Candidate pairs among `alive`: each leaf with its next kWindow along a Morton curve over the
// survivors' box, and again with the curve shifted by half a cell of the coarsest quarter of the box.
// `curveOrder`: `alive` along the first curve.
void curveNeighbours(const std::vector<glm::vec3>& c, const std::vector<uint32_t>& alive, std::vector<Edge>* edges,
                     std::vector<uint32_t>* curveOrder) {
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (uint32_t i : alive) lo = glm::min(lo, glm::dvec3(c[i])), hi = glm::max(hi, glm::dvec3(c[i]));
    double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    if (!(extent > 0.0)) extent = 1.0;
    const double cells = double(1u << kMortonBits);
    std::vector<std::pair<uint64_t, uint32_t>> curve(alive.size());
    for (int shifted = 0; shifted < 2; ++shifted) {
        const double shift = shifted ? 0.125 * extent : 0.0;
        const double scale = cells / (extent * (shifted ? 1.25 : 1.0));
        for (size_t n = 0; n < alive.size(); ++n) {
            uint64_t code = 0;
            for (int k = 0; k < 3; ++k) {
                const double u = (double(c[alive[n]][k]) - lo[k] + shift) * scale;
                code |= spreadBits(uint64_t(std::clamp(u, 0.0, cells - 1.0))) << k;
            }
            curve[n] = {code, alive[n]};
        }
        std::sort(curve.begin(), curve.end());
        if (!shifted)
            for (const auto& entry : curve) curveOrder->push_back(entry.second);
        for (size_t n = 0; n < curve.size(); ++n)
            for (size_t m = n + 1; m < std::min(curve.size(), n + 1 + kWindow); ++m) {
                const uint32_t a = curve[n].second, b = curve[m].second;
                edges->push_back({glm::length(c[a] - c[b]), std::min(a, b), std::max(a, b)});
            }
    }
}

// One round: pairs among `alive`, closest first, each leaf in at most one pair. Returns the
// dropped leaves; partner[dropped] = the survivor standing for it; `alive` keeps the survivors.
std::vector<uint32_t> dropRound(const std::vector<glm::vec3>& c, std::vector<uint32_t>& alive, std::vector<uint32_t>& partner) {
    std::vector<Edge> edges;
    edges.reserve(alive.size() * 2 * kWindow);
    std::vector<uint32_t> along;
    const std::vector<uint32_t>* curveOrder = &along;
    curveNeighbours(c, alive, &edges, &along);
    std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
        return x.distance < y.distance || (x.distance == y.distance && (x.a < y.a || (x.a == y.a && x.b < y.b)));
    });
    std::vector<uint32_t> dropped;
    std::vector<uint8_t> paired(c.size(), 0);
    auto pair = [&](uint32_t a, uint32_t b) {
        paired[a] = paired[b] = 1;
        const bool keepA = (mix(a) & 1u) != 0;
        const uint32_t keep = keepA ? a : b, drop = keepA ? b : a;
        partner[drop] = keep;
        dropped.push_back(drop);
    };
    for (const Edge& e : edges)
        if (!paired[e.a] && !paired[e.b]) pair(e.a, e.b);
    // Leaves whose candidates were all taken pair with each other along the curve, so that every
    // round halves every region alike (an unpaired leaf would stand for twice its share).
    uint32_t waiting = kNone;
    for (uint32_t i : *curveOrder) {
        if (paired[i]) continue;
        if (waiting == kNone) {
            waiting = i;
        } else {
            pair(std::min(waiting, i), std::max(waiting, i));
            waiting = kNone;
        }
    }
    std::vector<uint32_t> survivors;
    survivors.reserve(alive.size() - dropped.size());
    for (uint32_t i : alive)
        if (partner[i] == kNone) survivors.push_back(i);
    alive.swap(survivors);
    return dropped;
}

// Per 1-based leaf id: the mean of the vertices carrying it, and the summed area of its triangles.
struct LeafStats {
    std::vector<glm::dvec3> centre;  // [id]
    std::vector<double> area;        // [id]
    std::vector<uint32_t> vertices;  // [id]
};

LeafStats leafStats(const CanopyGeometry& g) {
    LeafStats s;
    const size_t n = size_t(g.leafCount) + 1;
    s.centre.assign(n, glm::dvec3(0.0));
    s.area.assign(n, 0.0);
    s.vertices.assign(n, 0);
    auto position = [&](uint32_t v) { return glm::dvec3(g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]); };
    for (uint32_t v = 0; v < g.leafIds.size(); ++v) {
        const uint32_t id = g.leafIds[v];
        if (id == 0 || id > g.leafCount) continue;
        s.centre[id] += position(v);
        ++s.vertices[id];
    }
    for (size_t id = 1; id < n; ++id)
        if (s.vertices[id] > 0) s.centre[id] /= double(s.vertices[id]);
    for (size_t t = 0; t + 2 < g.indices.size(); t += 3) {
        const uint32_t id = g.leafIds[g.indices[t]];
        if (id == 0 || id > g.leafCount) continue;
        const glm::dvec3 a = position(g.indices[t]), b = position(g.indices[t + 1]), c = position(g.indices[t + 2]);
        s.area[id] += 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    return s;
}

// Stable bucket sort of the triangles by the rank of their leaf (rankOfId[id], ids without a rank:
// `ranks`, i.e. after every leaf). Returns the index count per rank (ranks + 1 entries).
std::vector<uint32_t> sortTrianglesByRank(std::vector<uint32_t>& indices, const std::vector<uint32_t>& vertexLeafIds,
                                          const std::vector<uint32_t>& rankOfId, uint32_t ranks) {
    auto rankOf = [&](size_t t) {
        const uint32_t v = indices[t];
        const uint32_t id = v < vertexLeafIds.size() ? vertexLeafIds[v] : 0u;
        return id < rankOfId.size() ? rankOfId[id] : ranks;
    };
    std::vector<uint32_t> counts(size_t(ranks) + 2, 0);
    for (size_t t = 0; t + 2 < indices.size(); t += 3) counts[rankOf(t) + 1] += 3;
    std::vector<uint32_t> start(counts);
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<uint32_t> sorted(indices.size());
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        uint32_t& at = start[rankOf(t)];
        std::copy(indices.begin() + long(t), indices.begin() + long(t) + 3, sorted.begin() + at);
        at += 3;
    }
    indices.swap(sorted);
    return std::vector<uint32_t>(counts.begin() + 1, counts.end());
}

std::vector<uint32_t> rankOfIds(const std::vector<uint32_t>& order, uint32_t idCount) {
    std::vector<uint32_t> rank(size_t(idCount) + 1, uint32_t(order.size()));
    for (uint32_t r = 0; r < order.size(); ++r)
        if (order[r] <= idCount) rank[order[r]] = r;
    return rank;
}

}  // namespace

std::vector<uint32_t> spreadLeafOrder(const std::vector<glm::vec3>& leafCentres) {
    const uint32_t n = uint32_t(leafCentres.size());
    if (n == 0) return {};
    // Non-finite centres would make the curve meaningless: they sort as the origin.
    std::vector<glm::vec3> c(leafCentres);
    for (glm::vec3& p : c)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) p = glm::vec3(0.f);
    std::vector<uint32_t> alive(n), partner(n, kNone);
    std::iota(alive.begin(), alive.end(), 0u);
    std::vector<std::vector<uint32_t>> rounds;
    // Each round pairs at least the closest candidate pair, so it always drops a leaf.
    while (alive.size() > 1) rounds.push_back(dropRound(c, alive, partner));
    std::vector<uint32_t> order = alive, rank(n, 0);
    for (size_t r = rounds.size(); r-- > 0;) {
        for (uint32_t i = 0; i < order.size(); ++i) rank[order[i]] = i;
        std::vector<uint32_t>& dropped = rounds[r];
        std::stable_sort(dropped.begin(), dropped.end(), [&](uint32_t a, uint32_t b) { return rank[partner[a]] < rank[partner[b]]; });
        order.insert(order.end(), dropped.begin(), dropped.end());
    }
    return order;
}

FoliageLod orderFoliageForLod(CanopyGeometry& geometry) {
    FoliageLod lod;
    const uint32_t n = geometry.leafCount;
    lod.leafCount = n;
    const LeafStats stats = leafStats(geometry);
    std::vector<glm::vec3> centres(n);
    for (uint32_t id = 1; id <= n; ++id) centres[id - 1] = glm::vec3(stats.centre[id]);
    const std::vector<uint32_t> order0 = spreadLeafOrder(centres);
    lod.order.resize(n);
    for (uint32_t r = 0; r < n; ++r) lod.order[r] = order0[r] + 1;
    const std::vector<uint32_t> perRank = sortTrianglesByRank(geometry.indices, geometry.leafIds, rankOfIds(lod.order, n), n);

    lod.prefixIndices.assign(size_t(n) + 1, 0);
    lod.prefixArea.assign(size_t(n) + 1, 0.0);
    lod.prefixOpacityArea.assign(size_t(n) + 1, 0.0);
    uint32_t leavesWithArea = 0;
    for (uint32_t r = 0; r < n; ++r) {
        const uint32_t id = lod.order[r];
        const double opacity = geometry.leafTransparency.empty() ? 1.0 : 1.0 - double(geometry.leafTransparency[id - 1]);
        lod.prefixIndices[r + 1] = lod.prefixIndices[r] + perRank[r];
        lod.prefixArea[r + 1] = lod.prefixArea[r] + stats.area[id];
        lod.prefixOpacityArea[r + 1] = lod.prefixOpacityArea[r] + stats.area[id] * std::clamp(opacity, 0.0, 1.0);
        leavesWithArea += stats.area[id] > 0.0 ? 1u : 0u;
    }
    lod.leafSize = leavesWithArea > 0 ? float(std::sqrt(lod.prefixArea[n] / leavesWithArea)) : 0.f;

    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    double radius = 0.0;
    for (uint32_t v = 0; v < geometry.leafIds.size(); ++v) {
        const uint32_t id = geometry.leafIds[v];
        if (id == 0 || id > n) continue;
        const glm::dvec3 p(geometry.positions[3 * v], geometry.positions[3 * v + 1], geometry.positions[3 * v + 2]);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
        radius = std::max(radius, glm::length(p - stats.centre[id]));
    }
    lod.leafRadius = float(radius);
    if (lo.x <= hi.x) {
        const glm::dvec3 centre = 0.5 * (lo + hi);
        double crown = 0.0;
        for (uint32_t v = 0; v < geometry.leafIds.size(); ++v)
            if (geometry.leafIds[v] > 0 && geometry.leafIds[v] <= n)
                crown = std::max(crown, glm::length(glm::dvec3(geometry.positions[3 * v], geometry.positions[3 * v + 1],
                                                               geometry.positions[3 * v + 2]) - centre));
        lod.crownCentre = glm::vec3(centre);
        lod.crownRadius = float(crown);
    }
    return lod;
}

void reorderTrianglesByLeafOrder(std::vector<uint32_t>& indices, const std::vector<uint32_t>& vertexLeafIds,
                                 const std::vector<uint32_t>& order) {
    uint32_t largest = 0;
    for (uint32_t id : order) largest = std::max(largest, id);
    sortTrianglesByRank(indices, vertexLeafIds, rankOfIds(order, largest), uint32_t(order.size()));
}

}  // namespace canopy::scene
