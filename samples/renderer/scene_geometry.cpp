#include "scene_geometry.h"

#include <canopy/lighting.h>

#include <algorithm>

#include "camera.h"

namespace canopy::render {

namespace {

bool checkPrimitive(const scene::Primitive& prim, size_t index, std::string* error) {
    const std::string label = "primitive " + std::to_string(index) + " ('" + prim.name + "')";
    if (prim.indices.size() % 3 != 0) {
        *error = label + ": index count " + std::to_string(prim.indices.size()) + " is not a multiple of 3";
        return false;
    }
    for (uint32_t i : prim.indices)
        if (i >= prim.positions.size()) {
            *error = label + ": index " + std::to_string(i) + " out of range (" + std::to_string(prim.positions.size()) +
                     " vertices)";
            return false;
        }
    for (const glm::vec3& v : prim.positions)
        if (!isFinite(v)) {
            *error = label + ": non-finite vertex position";
            return false;
        }
    return true;
}

// The primitive's normals, or area-weighted vertex normals from its triangles when it has none.
std::vector<glm::vec3> normalsOf(const scene::Primitive& prim) {
    if (prim.normals.size() == prim.positions.size()) return prim.normals;
    std::vector<glm::vec3> normals(prim.positions.size(), glm::vec3(0.f));
    for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
        const uint32_t a = prim.indices[t], b = prim.indices[t + 1], c = prim.indices[t + 2];
        const glm::vec3 fn = glm::cross(prim.positions[b] - prim.positions[a], prim.positions[c] - prim.positions[a]);
        normals[a] += fn;
        normals[b] += fn;
        normals[c] += fn;
    }
    return normals;
}

float surfaceClassValue(scene::SurfaceClass surface) {
    return surface == scene::SurfaceClass::Foliage    ? kClassFoliage
           : surface == scene::SurfaceClass::Occluder ? kClassOccluder
                                                      : kClassReceiver;
}

bool decodedTexture(const scene::Scene& scene, int index) {
    if (index < 0 || size_t(index) >= scene.textures.size()) return false;
    const scene::Texture& tex = scene.textures[size_t(index)];
    return tex.width > 0 && tex.height > 0 && tex.rgba.size() == size_t(tex.width) * tex.height * 4;
}

const scene::Material* materialOf(const scene::Scene& scene, const scene::Primitive& prim) {
    return prim.material >= 0 && size_t(prim.material) < scene.materials.size() ? &scene.materials[size_t(prim.material)] : nullptr;
}

// The draw of a primitive: material constants (scene_common.glsl's DrawPush) and its texture.
Draw drawOf(const scene::Scene& scene, const scene::Primitive& prim, bool canopyLighting, LeafModel leafModel) {
    const scene::Material* material = materialOf(scene, prim);
    Draw draw;
    draw.surface = prim.surface;
    draw.push.baseColor = material ? material->baseColor : glm::vec4(0.8f, 0.8f, 0.8f, 1.f);
    const bool masked = material && material->alphaMode != scene::AlphaMode::Opaque;
    draw.push.params.x = masked ? material->alphaCutoff : -1.f;
    draw.push.params.y = surfaceClassValue(prim.surface);
    if (material && decodedTexture(scene, material->baseColorTexture)) draw.texture = material->baseColorTexture;
    draw.push.params.z = draw.texture >= 0 ? 1.f : 0.f;
    // A normal map needs the uvs it is sampled at and normals to build the tangent frame around.
    const std::vector<glm::vec2>& normalUvs = material && material->normalTexCoord == 1 ? prim.texcoords1 : prim.texcoords;
    if (material && decodedTexture(scene, material->normalTexture) && normalUvs.size() == prim.positions.size() &&
        std::isfinite(material->normalScale))
        draw.normalTexture = material->normalTexture;
    draw.push.surface = glm::vec4(draw.normalTexture >= 0 ? material->normalScale : 0.f, draw.normalTexture >= 0 ? 1.f : 0.f, 0.f, 0.f);
    draw.push.params.w = (draw.isLeaf() || (material && material->doubleSided)) ? 1.f : 0.f;
    const float alpha = material ? material->transparency : 0.3f;
    const float thickness = material ? material->thickness : 0.5f;
    // z, w: the per-draw constants of the transmittance and of Eq. 6 (see scene_common.glsl).
    draw.push.leaf = glm::vec4(alpha, thickness, canopy::leafLogOverOpacity(alpha),
                               canopy::leafTransmittedFraction(thickness, thickness));
    // The physical leaf: xyz its diffuse transmittance factor per channel, t times the colour factor
    // (T = t C in the shader); its lamina passes nothing straight (scene_main.frag's constants).
    if (leafModel == LeafModel::Physical) draw.push.leaf = glm::vec4(leafTransmissionFactor(material), 0.f);
    draw.caster = canopyLighting ? prim.surface == scene::SurfaceClass::Occluder
                                 : prim.surface != scene::SurfaceClass::Receiver;
    return draw;
}

// The world bounds of an instanced primitive: its object box's corners through every transform.
void addInstancedBounds(const Bounds& object, const std::vector<glm::mat4>& transforms, bool caster, PackedScene* packed) {
    for (const glm::mat4& m : transforms)
        for (int c = 0; c < 8; ++c) {
            const glm::vec3 w(m * glm::vec4((c & 1) ? object.hi.x : object.lo.x, (c & 2) ? object.hi.y : object.lo.y,
                                            (c & 4) ? object.hi.z : object.lo.z, 1.f));
            packed->all.add(w);
            if (caster) packed->casters.add(w);
        }
}

// The tangent frame of a normal-mapped draw: the file's (or loader's) tangents, else made from the
// normal map's uvs here (scene::generateTangents on a copy: scenes built in code need not carry them).
std::vector<glm::vec4> tangentsOf(const scene::Scene& scene, const scene::Primitive& prim, const std::vector<glm::vec3>& normals) {
    if (prim.tangents.size() == prim.positions.size()) return prim.tangents;
    scene::Primitive copy;
    copy.positions = prim.positions;
    copy.normals = normals;
    copy.indices = prim.indices;
    const scene::Material& material = scene.materials[size_t(prim.material)];
    copy.texcoords = material.normalTexCoord == 1 ? prim.texcoords1 : prim.texcoords;
    scene::generateTangents(copy, 0);
    return copy.tangents;
}

// COLOR_0 as RGBA16 UNORM (Vertex::color): clamped to [0, 1] as glTF's colours are (a non-finite
// channel is white), rounded to the nearest step.
void packColor(const glm::vec4& color, uint16_t out[4]) {
    for (int k = 0; k < 4; ++k) out[k] = uint16_t(std::lround(std::clamp(std::isfinite(color[k]) ? color[k] : 1.f, 0.f, 1.f) * 65535.f));
}

// Appends the vertices (as stored: object space for an instanced asset, whose tangents the vertex
// shader turns with the instance); world-space ones grow the bounds directly, instanced ones through
// `transforms`. Sets draw->objectBounds, the box of the vertices as stored.
void appendVertices(const scene::Scene& scene, const scene::Primitive& prim, const std::vector<glm::mat4>* transforms,
                    PackedScene* packed, Draw* draw) {
    const std::vector<glm::vec3> normals = normalsOf(prim);
    const size_t n = prim.positions.size();
    const std::vector<glm::vec2> uvs = scene::baseColorTexcoords(scene, prim);
    std::vector<glm::vec4> tangents;
    const std::vector<glm::vec2>* normalUvs = nullptr;
    if (draw->normalTexture >= 0) {
        tangents = tangentsOf(scene, prim, normals);
        normalUvs = scene.materials[size_t(prim.material)].normalTexCoord == 1 ? &prim.texcoords1 : &prim.texcoords;
    }
    const std::vector<glm::vec4>* colors = scene::vertexColorsOf(prim);
    draw->vertexColors = colors != nullptr;
    const bool caster = draw->caster;
    Bounds& object = draw->objectBounds;
    for (size_t v = 0; v < n; ++v) {
        Vertex vertex{};
        vertex.position = prim.positions[v];
        const float len = glm::length(normals[v]);
        vertex.normal = std::isfinite(len) && len > 0.f ? normals[v] / len : glm::vec3(0.f, 1.f, 0.f);
        if (uvs.size() == n) vertex.texcoord = uvs[v];
        if (tangents.size() == n) vertex.tangent = tangents[v];
        if (normalUvs) vertex.normalTexcoord = (*normalUvs)[v];
        if (prim.ambientFront.size() == n) vertex.ambientFront = prim.ambientFront[v];
        if (prim.ambientBack.size() == n) vertex.ambientBack = prim.ambientBack[v];
        packColor(colors ? (*colors)[v] : glm::vec4(1.f), vertex.color);
        packed->vertices.push_back(vertex);
        object.add(vertex.position);
        if (transforms) continue;
        packed->all.add(vertex.position);
        if (caster) packed->casters.add(vertex.position);
    }
    if (transforms && !object.empty()) addInstancedBounds(object, *transforms, caster, packed);
}

// The instance records' layout (the identity, then every set's transforms), each transform checked;
// false naming a bad one. The records themselves are written later, once (writeInstanceRecords).
bool packInstances(const scene::Scene& scene, PackedScene* packed, std::string* error) {
    packed->instanceRecordCount = 1;
    for (size_t s = 0; s < scene.instanceSets.size(); ++s) {
        packed->setFirstInstance.push_back(uint32_t(packed->instanceRecordCount));
        const std::vector<glm::mat4>& transforms = scene.instanceSets[s].transforms;
        for (size_t i = 0; i < transforms.size(); ++i)
            for (int k = 0; k < 16; ++k)
                if (!std::isfinite(transforms[i][k / 4][k % 4]) || std::abs(transforms[i][k / 4][k % 4]) > 1e18f) {
                    *error = "instance set " + std::to_string(s) + " ('" + scene.instanceSets[s].name + "') instance " +
                             std::to_string(i) + ": the transform is not finite or beyond 1e18";
                    return false;
                }
        packed->instanceRecordCount += transforms.size();
    }
    return true;
}

}  // namespace

glm::vec3 leafTransmissionFactor(const scene::Material* material) {
    if (!material) return glm::vec3(0.3f);
    return std::clamp(std::isfinite(material->transparency) ? material->transparency : 0.f, 0.f, 1.f) * material->transmissionColor;
}

glm::vec4 sceneLeafLayer(const scene::Scene& scene) {
    glm::dvec4 sum(0.0);
    for (const scene::Leaf& leaf : scene.leaves) {
        const scene::Material* m = leaf.primitive < scene.primitives.size() ? materialOf(scene, scene.primitives[leaf.primitive]) : nullptr;
        sum += glm::dvec4(m ? glm::dvec3(m->baseColor) : glm::dvec3(0.8), std::clamp(double(leaf.transparency), 0.0, 1.0));
    }
    return scene.leaves.empty() ? glm::vec4(0.f) : glm::vec4(sum / double(scene.leaves.size()));
}

namespace {
// A foliage primitive's positions added to `box`, and its one-sided area.
double foliageArea(const scene::Primitive& p, Bounds* box) {
    for (const glm::vec3& q : p.positions) box->add(q);
    double area = 0.0;
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        const glm::dvec3 a(p.positions[p.indices[t]]), b(p.positions[p.indices[t + 1]]), c(p.positions[p.indices[t + 2]]);
        area += 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    return area;
}
}  // namespace

glm::vec4 crownSphereOf(const scene::Scene& scene, float* meanLeavesOnRay) {
    Bounds box;
    double area = 0.0;
    for (const scene::Primitive& p : scene.primitives)
        if (p.surface == scene::SurfaceClass::Foliage && p.instanceSet < 0) area += foliageArea(p, &box);
    *meanLeavesOnRay = 0.f;
    if (box.empty()) return glm::vec4(0.f);
    const glm::vec3 half = 0.5f * (box.hi - box.lo);
    const float radius = (half.x + half.y + half.z) / 3.f;
    if (!(radius > 0.f)) return glm::vec4(0.f);
    *meanLeavesOnRay = float(0.5 * area / (3.14159265358979323846 * double(radius) * double(radius)));
    return glm::vec4(0.5f * (box.lo + box.hi), radius);
}

glm::vec4 instancedCrownOf(const scene::Scene& scene, const PackedScene& packed, float* meanLeavesOnRay) {
    // Per instance set: its foliage's box and one-sided area in object space, and the instances' mean
    // linear scale (the cube root of |det|, the same from the records' rows as from the columns); the
    // crown is the instance-weighted mean of the sets'.
    double radiusSum = 0.0, areaSum = 0.0, instances = 0.0;
    for (size_t set = 0; set < scene.instanceSets.size() && set < packed.setFirstInstance.size(); ++set) {
        Bounds box;
        double area = 0.0;
        for (const scene::Primitive& p : scene.primitives)
            if (p.surface == scene::SurfaceClass::Foliage && p.instanceSet == int(set)) area += foliageArea(p, &box);
        const uint32_t count = setInstanceCount(packed, set);
        if (box.empty() || count == 0) continue;
        const InstanceRecord* records = packed.instances + packed.setFirstInstance[set];
        double scale = 0.0;
        for (uint32_t i = 0; i < count; ++i) {
            const glm::vec4* rows = records[i].rows;
            scale += std::cbrt(std::abs(double(glm::determinant(glm::mat3(glm::vec3(rows[0]), glm::vec3(rows[1]), glm::vec3(rows[2]))))));
        }
        scale /= double(count);
        const glm::vec3 half = 0.5f * (box.hi - box.lo);
        radiusSum += double(count) * scale * double(half.x + half.y + half.z) / 3.0;
        areaSum += double(count) * scale * scale * area;
        instances += double(count);
    }
    *meanLeavesOnRay = 0.f;
    const double radius = instances > 0.0 ? radiusSum / instances : 0.0;
    if (!(radius > 0.0) || !std::isfinite(radius)) return glm::vec4(0.f);
    *meanLeavesOnRay = float(0.5 * (areaSum / instances) / (3.14159265358979323846 * radius * radius));
    return glm::vec4(0.f, 0.f, 0.f, float(radius));
}

InstanceRecord instanceRecord(const glm::mat4& m) {
    InstanceRecord r{};
    for (int row = 0; row < 3; ++row) r.rows[row] = glm::vec4(m[0][row], m[1][row], m[2][row], m[3][row]);
    return r;
}

void writeInstanceRecords(const scene::Scene& scene, InstanceRecord* out) {
    *out++ = instanceRecord(glm::mat4(1.f));
    for (const scene::InstanceSet& set : scene.instanceSets)
        for (const glm::mat4& m : set.transforms) *out++ = instanceRecord(m);
}

glm::mat4 recordTransform(const InstanceRecord& record) {
    // Row r of the affine transform is column r of its transpose.
    return glm::transpose(glm::mat4(record.rows[0], record.rows[1], record.rows[2], glm::vec4(0.f, 0.f, 0.f, 1.f)));
}

uint32_t setInstanceCount(const PackedScene& packed, size_t set) {
    if (set >= packed.setFirstInstance.size()) return 0;
    const size_t end = set + 1 < packed.setFirstInstance.size() ? packed.setFirstInstance[set + 1] : packed.instanceRecordCount;
    return uint32_t(end - packed.setFirstInstance[set]);
}

bool packScene(const scene::Scene& scene, bool canopyLighting, LeafModel leafModel, PackedScene* packed, std::string* error) {
    *packed = {};
    if (!packInstances(scene, packed, error)) return false;
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& prim = scene.primitives[p];
        if (prim.positions.empty() || prim.indices.empty()) continue;
        if (!checkPrimitive(prim, p, error)) return false;
        const bool instanced = prim.instanceSet >= 0 && size_t(prim.instanceSet) < scene.instanceSets.size();
        const std::vector<glm::mat4>* transforms = instanced ? &scene.instanceSets[size_t(prim.instanceSet)].transforms : nullptr;
        if (transforms && transforms->empty()) continue;
        Draw draw = drawOf(scene, prim, canopyLighting, leafModel);
        draw.firstIndex = uint32_t(packed->indices.size());
        draw.indexCount = uint32_t(prim.indices.size());
        draw.vertexOffset = int32_t(packed->vertices.size());
        if (transforms) {
            draw.firstInstance = packed->setFirstInstance[size_t(prim.instanceSet)];
            draw.instanceCount = uint32_t(transforms->size());
            // The set's self-shadow slot + 1 (scene_main.vert; 0: none): the set's index (FoliageAssets).
            if (size_t(prim.instanceSet) < layout::kMaxSelfShadowAssets) draw.push.surface.z = float(prim.instanceSet + 1);
        }
        appendVertices(scene, prim, transforms, packed, &draw);
        draw.primitive = uint32_t(p);
        packed->draws.push_back(draw);
        packed->counts.drawnTriangles += prim.indices.size() / 3 * draw.instanceCount;
        packed->indices.insert(packed->indices.end(), prim.indices.begin(), prim.indices.end());
        if (draw.texture >= 0 &&
            std::find(packed->usedTextures.begin(), packed->usedTextures.end(), draw.texture) == packed->usedTextures.end())
            packed->usedTextures.push_back(draw.texture);
        if (draw.normalTexture >= 0 &&
            std::find(packed->usedNormalTextures.begin(), packed->usedNormalTextures.end(), draw.normalTexture) ==
                packed->usedNormalTextures.end())
            packed->usedNormalTextures.push_back(draw.normalTexture);
        packed->counts.primitives++;
        packed->counts.triangles += prim.indices.size() / 3;
        if (draw.isLeaf()) packed->counts.foliageTriangles += prim.indices.size() / 3;
    }
    if (packed->draws.empty()) {
        *error = "the scene has no triangles to render";
        return false;
    }
    packed->counts.leaves = scene.leaves.size();
    packed->counts.textures = packed->usedTextures.size();
    packed->counts.instanceSets = scene.instanceSets.size();
    packed->counts.instances = packed->instanceRecordCount - 1;
    return true;
}

}  // namespace canopy::render
