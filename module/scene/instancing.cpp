// Instance sets in the scene model (issue 13): a tree asset's primitives in object space, drawn once
// per transform. What needs world space either goes through the transforms (bounds) or flattens the
// sets (expandInstances, the scene a loader gave before instances were kept).
#include <canopy/scene.h>

#include <algorithm>
#include <cmath>

namespace canopy::scene {

size_t Scene::instanceCount(const Primitive& p) const {
    if (p.instanceSet < 0 || size_t(p.instanceSet) >= instanceSets.size()) return 1;
    return instanceSets[size_t(p.instanceSet)].transforms.size();
}

namespace {

glm::vec3 unitOr(const glm::dvec3& v, const glm::vec3& fallback) {
    const double len = glm::length(v);
    return len > 1e-30 && std::isfinite(len) ? glm::vec3(v / len) : fallback;
}

}  // namespace

void transformPrimitive(Primitive& p, const glm::dmat4& m) {
    const glm::dmat3 linear(m);
    const double det = glm::determinant(linear);
    // The cofactor matrix is det * inverse transpose: it maps normals like the inverse transpose and
    // stays finite for flattened (det = 0) transforms.
    const glm::dmat3 cofactor = glm::dmat3(glm::cross(linear[1], linear[2]), glm::cross(linear[2], linear[0]),
                                           glm::cross(linear[0], linear[1]));
    const double mirror = det < 0.0 ? -1.0 : 1.0;
    for (glm::vec3& v : p.positions) v = glm::vec3(m * glm::dvec4(glm::dvec3(v), 1.0));
    for (glm::vec3& n : p.normals) n = unitOr(mirror * (cofactor * glm::dvec3(n)), n);
    for (glm::vec4& t : p.tangents) t = glm::vec4(unitOr(linear * glm::dvec3(t), glm::vec3(t)), float(t.w * mirror));
    if (det < 0.0)
        for (size_t i = 0; i + 2 < p.indices.size(); i += 3) std::swap(p.indices[i + 1], p.indices[i + 2]);
}

Scene expandInstances(const Scene& in) {
    Scene out;
    out.source = in.source;
    out.materials = in.materials;
    out.textures = in.textures;
    out.warnings = in.warnings;
    out.bakeSettings = in.bakeSettings;
    // Leaves are re-listed primitive by primitive: each instance gets its own copies.
    for (const Primitive& p : in.primitives) {
        const size_t copies = in.instanceCount(p);
        for (size_t k = 0; k < copies; ++k) {
            Primitive q = p;
            q.instanceSet = -1;
            if (p.instanceSet >= 0 && size_t(p.instanceSet) < in.instanceSets.size()) {
                q.world = in.instanceSets[size_t(p.instanceSet)].transforms[k];
                transformPrimitive(q, glm::dmat4(q.world));
            }
            const uint32_t index = uint32_t(out.primitives.size());
            if (q.surface == SurfaceClass::Foliage && !q.leafIds.empty()) {
                // Renumber: leaf id L of the source becomes a new id of this copy.
                std::vector<uint32_t> remap;
                for (uint32_t& id : q.leafIds) {
                    if (id == 0 || id > in.leaves.size()) continue;
                    if (remap.size() < id) remap.resize(id, 0);
                    if (remap[id - 1] == 0) {
                        Leaf leaf = in.leaves[id - 1];
                        leaf.primitive = index;
                        out.leaves.push_back(leaf);
                        remap[id - 1] = uint32_t(out.leaves.size());
                    }
                    id = remap[id - 1];
                }
            }
            out.primitives.push_back(std::move(q));
        }
    }
    return out;
}

}  // namespace canopy::scene
