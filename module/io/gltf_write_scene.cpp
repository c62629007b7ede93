// saveSceneGeometry (canopy/gltf.h): a scene's own geometry as a new .glb, without an input file --
// `canopy render --save-posed` writes the tree deformed by the wind at time T with it, so that any
// ray caster can check the light map of that pose. One mesh and one node per primitive, in world
// space, so loadScene reads the same positions back bit for bit.
#include <canopy/atomic_file.h>
#include <canopy/gltf.h>

#include "gltf_internal.h"

#include <algorithm>
#include <cstring>
#include <filesystem>

namespace canopy::gltf {

namespace {

// Appends `bytes` to buffer 0 (4-byte aligned) as a bufferView and an accessor; returns the accessor.
int addAccessor(tinygltf::Model& model, const void* bytes, size_t size, int componentType, int type, size_t count, int target) {
    std::vector<unsigned char>& data = model.buffers[0].data;
    data.resize((data.size() + 3) & ~size_t(3));
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    view.target = target;
    data.insert(data.end(), static_cast<const unsigned char*>(bytes), static_cast<const unsigned char*>(bytes) + size);
    model.bufferViews.push_back(view);
    tinygltf::Accessor accessor;
    accessor.bufferView = int(model.bufferViews.size() - 1);
    accessor.componentType = componentType;
    accessor.type = type;
    accessor.count = count;
    model.accessors.push_back(accessor);
    return int(model.accessors.size() - 1);
}

int addVec3(tinygltf::Model& model, const std::vector<glm::vec3>& v, bool bounds) {
    const int a = addAccessor(model, v.data(), v.size() * 12, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, v.size(),
                              TINYGLTF_TARGET_ARRAY_BUFFER);
    if (bounds) {  // POSITION requires min and max
        glm::vec3 lo(INFINITY), hi(-INFINITY);
        for (const glm::vec3& p : v) lo = glm::min(lo, p), hi = glm::max(hi, p);
        model.accessors[size_t(a)].minValues = {lo.x, lo.y, lo.z};
        model.accessors[size_t(a)].maxValues = {hi.x, hi.y, hi.z};
    }
    return a;
}

tinygltf::Material materialOf(const scene::Material& m) {
    tinygltf::Material out;
    out.name = m.name;
    out.pbrMetallicRoughness.baseColorFactor = {m.baseColor.r, m.baseColor.g, m.baseColor.b, m.baseColor.a};
    out.pbrMetallicRoughness.metallicFactor = m.metallic;
    out.pbrMetallicRoughness.roughnessFactor = m.roughness;
    out.alphaMode = m.alphaMode == scene::AlphaMode::Mask ? "MASK" : m.alphaMode == scene::AlphaMode::Blend ? "BLEND" : "OPAQUE";
    out.alphaCutoff = m.alphaCutoff;
    out.doubleSided = m.doubleSided;
    // The leaf transparency loadScene reads back (diffuseTransmissionFactor).
    tinygltf::Value::Object transmission;
    transmission["diffuseTransmissionFactor"] = tinygltf::Value(double(m.transparency));
    if (m.transmissionColor != glm::vec3(1.f))
        transmission["diffuseTransmissionColorFactor"] = tinygltf::Value(tinygltf::Value::Array{
            tinygltf::Value(double(m.transmissionColor.r)), tinygltf::Value(double(m.transmissionColor.g)),
            tinygltf::Value(double(m.transmissionColor.b))});
    out.extensions["KHR_materials_diffuse_transmission"] = tinygltf::Value(transmission);
    return out;
}

void addPrimitive(tinygltf::Model& model, const scene::Primitive& p) {
    tinygltf::Primitive gp;
    gp.mode = TINYGLTF_MODE_TRIANGLES;
    gp.material = p.material;
    gp.attributes["POSITION"] = addVec3(model, p.positions, true);
    if (p.normals.size() == p.positions.size()) gp.attributes["NORMAL"] = addVec3(model, p.normals, false);
    if (p.texcoords.size() == p.positions.size())
        gp.attributes["TEXCOORD_0"] = addAccessor(model, p.texcoords.data(), p.texcoords.size() * 8, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                  TINYGLTF_TYPE_VEC2, p.texcoords.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
    if (p.surface == scene::SurfaceClass::Foliage && p.leafIds.size() == p.positions.size()) {
        // Vertex attributes cannot be UNSIGNED_INT in glTF: float holds ids exactly up to 2^24.
        std::vector<float> ids(p.leafIds.begin(), p.leafIds.end());
        gp.attributes["_LEAF_ID"] = addAccessor(model, ids.data(), ids.size() * 4, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR,
                                                ids.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    gp.indices = addAccessor(model, p.indices.data(), p.indices.size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                             p.indices.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    tinygltf::Value::Object record;
    record["class"] = tinygltf::Value(std::string(scene::surfaceClassName(p.surface)));
    record["reason"] = tinygltf::Value(std::string("recorded by the writer of this file (saveSceneGeometry)"));
    tinygltf::Value::Object extras;
    extras["canopy"] = tinygltf::Value(record);
    gp.extras = tinygltf::Value(extras);
    tinygltf::Mesh mesh;
    mesh.name = p.name;
    mesh.primitives.push_back(gp);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = p.name;
    node.mesh = int(model.meshes.size() - 1);
    model.nodes.push_back(node);
    model.scenes[0].nodes.push_back(int(model.nodes.size() - 1));
}

}  // namespace

Result saveSceneGeometry(const scene::Scene& s, const std::string& path, const std::string& generatorNote, std::string* error) {
    std::string problem;
    if (std::filesystem::path(path).extension() != ".glb") {
        if (error) *error = path + ": the geometry is written as .glb";
        return Result::InvalidArgument;
    }
    try {
        tinygltf::Model model;
        model.asset.version = "2.0";
        model.asset.generator = "Canopy " + std::to_string(CANOPY_VERSION_MAJOR) + "." + std::to_string(CANOPY_VERSION_MINOR) + "." +
                                std::to_string(CANOPY_VERSION_PATCH) + (generatorNote.empty() ? "" : " (" + generatorNote + ")");
        model.extensionsUsed.push_back("KHR_materials_diffuse_transmission");
        model.buffers.resize(1);
        model.scenes.resize(1);
        model.defaultScene = 0;
        for (const scene::Material& m : s.materials) model.materials.push_back(materialOf(m));
        for (const scene::Primitive& p : s.primitives) {
            if (p.positions.empty() || p.indices.empty()) continue;
            const bool validMaterial = p.material >= 0 && size_t(p.material) < s.materials.size();
            addPrimitive(model, p);
            if (!validMaterial) model.meshes.back().primitives[0].material = -1;
        }
        const bool ok = files::writeAtomically(
            path,
            [&](const std::string& temp, std::string* writeError) {
                tinygltf::TinyGLTF writer;
                if (writer.WriteGltfSceneToFile(&model, temp, true, true, false, /*writeBinary*/ true)) return true;
                *writeError = temp + ": tinygltf could not write the file";
                return false;
            },
            &problem);
        if (!ok) {
            if (error) *error = problem;
            return Result::InvalidArgument;
        }
        return Result::Success;
    } catch (const std::bad_alloc&) {
        if (error) *error = path + ": out of host memory writing the scene";
        return Result::OutOfHostMemory;
    } catch (const std::exception& e) {
        if (error) *error = path + ": " + e.what();
        return Result::InvalidArgument;
    }
}

}  // namespace canopy::gltf
