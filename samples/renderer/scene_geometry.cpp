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

// The draw of a primitive: material constants (scene_common.glsl's DrawPush) and its texture.
Draw drawOf(const scene::Scene& scene, const scene::Primitive& prim, bool canopyLighting) {
    const scene::Material* material =
        prim.material >= 0 && size_t(prim.material) < scene.materials.size() ? &scene.materials[prim.material] : nullptr;
    Draw draw;
    draw.surface = prim.surface;
    draw.push.baseColor = material ? material->baseColor : glm::vec4(0.8f, 0.8f, 0.8f, 1.f);
    const bool masked = material && material->alphaMode != scene::AlphaMode::Opaque;
    draw.push.params.x = masked ? material->alphaCutoff : -1.f;
    draw.push.params.y = surfaceClassValue(prim.surface);
    if (material && material->baseColorTexture >= 0 && size_t(material->baseColorTexture) < scene.textures.size()) {
        const scene::Texture& tex = scene.textures[material->baseColorTexture];
        if (tex.width > 0 && tex.height > 0 && tex.rgba.size() == size_t(tex.width) * tex.height * 4)
            draw.texture = material->baseColorTexture;
    }
    draw.push.params.z = draw.texture >= 0 ? 1.f : 0.f;
    draw.push.params.w = (draw.isLeaf() || (material && material->doubleSided)) ? 1.f : 0.f;
    const float alpha = material ? material->transparency : 0.3f;
    const float thickness = material ? material->thickness : 0.5f;
    // z, w: the per-draw constants of the transmittance and of Eq. 6 (see scene_common.glsl).
    draw.push.leaf = glm::vec4(alpha, thickness, canopy::leafLogOverOpacity(alpha),
                               canopy::leafTransmittedFraction(thickness, thickness));
    draw.caster = canopyLighting ? prim.surface == scene::SurfaceClass::Occluder
                                 : prim.surface != scene::SurfaceClass::Receiver;
    return draw;
}

void appendVertices(const scene::Primitive& prim, bool caster, PackedScene* packed) {
    const std::vector<glm::vec3> normals = normalsOf(prim);
    const size_t n = prim.positions.size();
    for (size_t v = 0; v < n; ++v) {
        Vertex vertex{};
        vertex.position = prim.positions[v];
        const float len = glm::length(normals[v]);
        vertex.normal = std::isfinite(len) && len > 0.f ? normals[v] / len : glm::vec3(0.f, 1.f, 0.f);
        if (prim.texcoords.size() == n) vertex.texcoord = prim.texcoords[v];
        if (prim.ambientFront.size() == n) vertex.ambientFront = prim.ambientFront[v];
        if (prim.ambientBack.size() == n) vertex.ambientBack = prim.ambientBack[v];
        packed->vertices.push_back(vertex);
        packed->all.add(vertex.position);
        if (caster) packed->casters.add(vertex.position);
    }
}

}  // namespace

bool packScene(const scene::Scene& scene, bool canopyLighting, PackedScene* packed, std::string* error) {
    *packed = {};
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& prim = scene.primitives[p];
        if (prim.positions.empty() || prim.indices.empty()) continue;
        if (!checkPrimitive(prim, p, error)) return false;
        Draw draw = drawOf(scene, prim, canopyLighting);
        draw.firstIndex = uint32_t(packed->indices.size());
        draw.indexCount = uint32_t(prim.indices.size());
        draw.vertexOffset = int32_t(packed->vertices.size());
        draw.primitive = uint32_t(p);
        packed->draws.push_back(draw);
        appendVertices(prim, draw.caster, packed);
        packed->indices.insert(packed->indices.end(), prim.indices.begin(), prim.indices.end());
        if (draw.texture >= 0 &&
            std::find(packed->usedTextures.begin(), packed->usedTextures.end(), draw.texture) == packed->usedTextures.end())
            packed->usedTextures.push_back(draw.texture);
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
    return true;
}

}  // namespace canopy::render
