// glTF 2.0 import into the CPU scene model (canopy::gltf): materials, the node graph with its
// instances, primitives flattened to world space, then classification and leaf splitting. The
// file is read and checked by gltf_read.cpp; what is read and what is ignored: docs/assets.md.
#include <canopy/gltf.h>

#include "gltf_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>

namespace canopy::gltf {

using namespace detail;
using scene::AlphaMode;
using scene::SurfaceClass;

namespace {

// ---------------------------------------------------------------------------------------------
// Materials and textures
// ---------------------------------------------------------------------------------------------

glm::vec4 factor4(const std::vector<double>& v, glm::vec4 fallback) {
    if (v.size() != 4) return fallback;
    glm::vec4 out;
    for (int i = 0; i < 4; ++i) out[i] = std::isfinite(v[size_t(i)]) ? float(v[size_t(i)]) : fallback[i];
    return out;
}

glm::vec4 valueVec4(const tinygltf::Value& v, glm::vec4 fallback) {
    if (!v.IsArray() || v.ArrayLen() != 4) return fallback;
    glm::vec4 out;
    for (int i = 0; i < 4; ++i) {
        const tinygltf::Value& e = v.Get(i);
        out[i] = e.IsNumber() && std::isfinite(e.GetNumberAsDouble()) ? float(e.GetNumberAsDouble()) : fallback[i];
    }
    return out;
}

int textureIndexOf(const tinygltf::Value& textureInfo) {
    if (!textureInfo.IsObject() || !textureInfo.Has("index")) return -1;
    const tinygltf::Value& idx = textureInfo.Get("index");
    return idx.IsNumber() ? int(idx.GetNumberAsDouble()) : -1;
}

// Converts a decoded tinygltf image (1..4 channels, 8 or 16 bits) to 8-bit RGBA.
bool toRgba8(const tinygltf::Image& img, scene::Texture* out) {
    if (img.width <= 0 || img.height <= 0 || img.component < 1 || img.component > 4 || (img.bits != 8 && img.bits != 16)) return false;
    const size_t pixels = size_t(img.width) * size_t(img.height);
    const size_t bytesPerChannel = size_t(img.bits / 8);
    if (img.image.size() < pixels * size_t(img.component) * bytesPerChannel) return false;
    out->width = uint32_t(img.width);
    out->height = uint32_t(img.height);
    out->rgba.resize(pixels * 4);
    for (size_t p = 0; p < pixels; ++p) {
        uint8_t c[4] = {0, 0, 0, 255};
        for (int k = 0; k < img.component; ++k) {
            const size_t at = (p * size_t(img.component) + size_t(k)) * bytesPerChannel;
            c[k] = bytesPerChannel == 1 ? img.image[at] : img.image[at + 1];  // little-endian: high byte second
        }
        if (img.component == 1) c[1] = c[2] = c[0];
        if (img.component == 2) {  // grey + alpha
            c[3] = c[1];
            c[1] = c[2] = c[0];
        }
        std::memcpy(&out->rgba[p * 4], c, 4);
    }
    return true;
}

// ---------------------------------------------------------------------------------------------
// Nodes
// ---------------------------------------------------------------------------------------------

struct Instance {
    int node;
    int instance;  // EXT_mesh_gpu_instancing instance, -1 = the node itself
    glm::dmat4 world;
};

std::string valuesText(const double* v, size_t n) {
    std::string out = "(";
    char buf[32];
    for (size_t i = 0; i < n; ++i) {
        std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", v[i]);
        out += buf;
    }
    return out + ")";
}

// What every placement must be, or it is refused with its JSON path: finite numbers, a rotation that
// is one (not of length 0), and no zero scale (a tree flattened to a plane or a point has no crown
// to light). A negative scale is legal glTF (a mirrored tree): it is kept and drawn mirrored, its
// winding swapped so that counter-clockwise stays the front. Returns "" when fine, else the problem,
// with *part = 0 (translation), 1 (rotation) or 2 (scale); absent parts are null. No string is made
// for a good placement: a file may have millions.
std::string trsProblem(const double* t, const double* r, const double* s, int* part) {
    const double* parts[3] = {t, r, s};
    const size_t sizes[3] = {3, 4, 3};
    for (int k = 0; k < 3; ++k) {
        *part = k;
        if (!parts[k]) continue;
        for (size_t i = 0; i < sizes[k]; ++i)
            if (!std::isfinite(parts[k][i])) return "component " + std::to_string(i) + " is not a finite number";
    }
    *part = 1;
    if (r && r[0] == 0.0 && r[1] == 0.0 && r[2] == 0.0 && r[3] == 0.0) return valuesText(r, 4) + " is not a rotation (a quaternion of length 0)";
    *part = 2;
    if (s && (s[0] == 0.0 || s[1] == 0.0 || s[2] == 0.0))
        return valuesText(s, 3) + " has a zero component: a flattened instance is refused (a negative scale mirrors and is kept)";
    return {};
}

// The node's local matrix, its parts checked (trsProblem; a matrix: finite and not singular).
glm::dmat4 checkedLocalMatrix(const tinygltf::Node& n, const std::string& path) {
    if (n.matrix.size() == 16) {
        for (double v : n.matrix)
            if (!std::isfinite(v)) throw LoadError{path + ".matrix: has an element that is not a finite number"};
        const glm::dmat4 m = localMatrix(n);
        if (glm::determinant(glm::dmat3(m)) == 0.0)
            throw LoadError{path + ".matrix: is singular (a zero scale): a flattened instance is refused"};
        return m;
    }
    int part = 0;
    const std::string problem = trsProblem(n.translation.size() == 3 ? n.translation.data() : nullptr,
                                           n.rotation.size() == 4 ? n.rotation.data() : nullptr, n.scale.size() == 3 ? n.scale.data() : nullptr, &part);
    static const char* const names[3] = {".translation", ".rotation", ".scale"};
    if (!problem.empty()) throw LoadError{path + names[part] + ": " + problem};
    return localMatrix(n);
}

// A composed world transform (parents, then the instance): "" when it is finite in the scene's float
// precision and not singular (scales multiplied down to 0), else the problem.
const char* worldProblem(const glm::dmat4& world) {
    const glm::mat4 single(world);
    for (int k = 0; k < 16; ++k)
        if (!std::isfinite(single[k / 4][k % 4])) return "the world transform (through its parents) is not finite in single precision";
    if (glm::determinant(glm::dmat3(world)) == 0.0 || glm::determinant(glm::mat3(single)) == 0.f)
        return "the world transform (through its parents) is singular (a zero scale)";
    return "";
}

// One node that draws a mesh, reached by the walk from the scene's roots (a node under two parents
// is reached twice), with its world matrix; its EXT_mesh_gpu_instancing instances are read later.
struct MeshNode {
    int node;
    glm::dmat4 world;
};

struct NodeWalk {
    const tinygltf::Model& model;
    std::vector<char> onPath;
    std::map<int, GpuInstanceAccessors> gpu;  // per node drawing a mesh: its EXT_mesh_gpu_instancing (count 0: none)
    std::vector<MeshNode> meshNodes;
    size_t instances = 0, visits = 0;

    size_t instancesOf(const MeshNode& m) const { return std::max<size_t>(gpu.at(m.node).count, 1); }
    // Instance i of `m` (i < instancesOf(m)) in world space, checked; `instance` = -1 for the node itself.
    glm::dmat4 instanceWorld(const MeshNode& m, size_t i, int* instance) const;
};

glm::dmat4 NodeWalk::instanceWorld(const MeshNode& m, size_t i, int* instance) const {
    const GpuInstanceAccessors& a = gpu.at(m.node);
    *instance = a.count ? int(i) : -1;
    if (!a.count) return m.world;
    glm::dvec3 t, sc;
    glm::dvec4 r;
    a.trs(i, &t, &r, &sc);
    int part = 0;
    const std::string problem = trsProblem(&t.x, a.views[1].count ? &r.x : nullptr, &sc.x, &part);
    static const char* const names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
    if (!problem.empty()) throw LoadError{a.path + names[part] + "[" + std::to_string(i) + "]: " + problem};
    const glm::dmat4 world = m.world * trsMatrix(t, r, sc);
    if (const char* bad = worldProblem(world); *bad)
        throw LoadError{a.path.substr(0, a.path.size() - 12) + " instance " + std::to_string(i) + ": " + bad};
    return world;
}

void walkNodes(NodeWalk& w, int node, const glm::dmat4& parent, size_t depth) {
    const tinygltf::Model& model = w.model;
    if (node < 0 || size_t(node) >= model.nodes.size()) throw LoadError{"node " + std::to_string(node) + " does not exist"};
    if (depth > kMaxNodeDepth) throw LoadError{"node hierarchy deeper than " + std::to_string(kMaxNodeDepth) + " levels"};
    const std::string path = "nodes[" + std::to_string(node) + "]";
    // A node may be shared by many parents (a DAG): the expansion can grow exponentially in the file
    // size, with or without meshes on the way.
    const size_t maxVisits = kMaxVisitsPerNode * model.nodes.size();
    if (++w.visits > maxVisits)
        throw LoadError{"the node graph expands to more than " + std::to_string(maxVisits) + " node visits (" +
                        std::to_string(kMaxVisitsPerNode) + " per node of the file): too many mesh instances through shared nodes"};
    w.onPath[size_t(node)] = 1;
    const tinygltf::Node& n = model.nodes[size_t(node)];
    const glm::dmat4 world = parent * checkedLocalMatrix(n, path);
    if (n.mesh >= 0) {
        if (const char* bad = worldProblem(world); *bad) throw LoadError{path + ": " + bad};
        auto [it, inserted] = w.gpu.try_emplace(node);
        if (inserted) it->second = gpuInstanceAccessors(model, node);
        w.meshNodes.push_back({node, world});
        w.instances += std::max<size_t>(it->second.count, 1);
        if (w.instances > kMaxInstances)
            throw LoadError{"the file has more than " + std::to_string(kMaxInstances) + " mesh instances (nodes and EXT_mesh_gpu_instancing)"};
    }
    for (size_t k = 0; k < n.children.size(); ++k) {
        const int child = n.children[k];
        if (child >= 0 && size_t(child) < model.nodes.size() && w.onPath[size_t(child)])
            throw LoadError{path + ".children[" + std::to_string(k) + "]: node " + std::to_string(child) +
                            " is its own ancestor (cycle in the node hierarchy)"};
        walkNodes(w, child, world, depth + 1);
    }
    w.onPath[size_t(node)] = 0;
}

NodeWalk walkScene(const tinygltf::Model& model) {
    std::vector<int> roots;
    if (!model.scenes.empty()) {
        const size_t sceneIndex = model.defaultScene >= 0 && size_t(model.defaultScene) < model.scenes.size() ? size_t(model.defaultScene) : 0;
        roots = model.scenes[sceneIndex].nodes;
    } else {
        // No scene: every node that is nobody's child is a root.
        std::vector<char> isChild(model.nodes.size(), 0);
        for (const tinygltf::Node& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && size_t(c) < isChild.size()) isChild[size_t(c)] = 1;
        for (size_t i = 0; i < model.nodes.size(); ++i)
            if (!isChild[i]) roots.push_back(int(i));
    }
    NodeWalk w{model, std::vector<char>(model.nodes.size(), 0), {}, {}, 0, 0};
    for (int r : roots) walkNodes(w, r, glm::dmat4(1.0), 0);
    for (const MeshNode& m : w.meshNodes)
        if (size_t(model.nodes[size_t(m.node)].mesh) >= model.meshes.size())
            throw LoadError{"node " + std::to_string(m.node) + " names mesh " + std::to_string(model.nodes[size_t(m.node)].mesh) +
                            " which does not exist"};
    return w;
}

// ---------------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------------

// KHR_texture_transform of one texture reference (an extension map of a textureInfo).
scene::TextureTransform textureTransformOf(const tinygltf::ExtensionMap& extensions) {
    scene::TextureTransform t;
    const auto it = extensions.find("KHR_texture_transform");
    if (it == extensions.end() || !it->second.IsObject()) return t;
    const tinygltf::Value& v = it->second;
    const auto vec2 = [&](const char* key, glm::vec2 fallback) {
        if (!v.Has(key) || !v.Get(key).IsArray() || v.Get(key).ArrayLen() != 2) return fallback;
        glm::vec2 out;
        for (int i = 0; i < 2; ++i) {
            const tinygltf::Value& e = v.Get(key).Get(i);
            out[i] = e.IsNumber() && std::isfinite(e.GetNumberAsDouble()) ? float(e.GetNumberAsDouble()) : fallback[i];
        }
        return out;
    };
    t.present = true;
    t.offset = vec2("offset", glm::vec2(0.f));
    t.scale = vec2("scale", glm::vec2(1.f));
    if (v.Has("rotation") && v.Get("rotation").IsNumber() && std::isfinite(v.Get("rotation").GetNumberAsDouble()))
        t.rotation = float(v.Get("rotation").GetNumberAsDouble());
    if (v.Has("texCoord") && v.Get("texCoord").IsNumber()) t.texCoord = int(v.Get("texCoord").GetNumberAsDouble());
    return t;
}

// Scene::textures index of glTF texture `gltfTexture` (-1 when it has no decoded image).
int sceneTextureOf(const tinygltf::Model& model, const std::vector<int>& imageToTexture, int gltfTexture) {
    if (gltfTexture < 0 || size_t(gltfTexture) >= model.textures.size()) return -1;
    const int image = model.textures[size_t(gltfTexture)].source;
    return image >= 0 && size_t(image) < imageToTexture.size() ? imageToTexture[size_t(image)] : -1;
}

// KHR_materials_diffuse_transmission, glTF's thin leaf: the factor t (default 0) and the colour factor
// (default white), each clamped to [0, 1]; a colour factor that is not three numbers is taken as white
// with a warning. Its two textures are not read (Canopy's leaf is one t per material): a warning
// names them, and the factors alone are used.
void readDiffuseTransmission(const tinygltf::Value& ext, const std::string& materialName, scene::Material& m,
                             std::vector<std::string>& warnings) {
    m.hasTransmission = true;
    double f = 0.0;  // the extension's default
    if (ext.IsObject() && ext.Has("diffuseTransmissionFactor") && ext.Get("diffuseTransmissionFactor").IsNumber())
        f = ext.Get("diffuseTransmissionFactor").GetNumberAsDouble();
    m.transparency = std::isfinite(f) ? float(std::clamp(f, 0.0, 1.0)) : 0.f;
    if (!ext.IsObject()) return;
    const std::string where = "material '" + materialName + "': KHR_materials_diffuse_transmission";
    if (ext.Has("diffuseTransmissionColorFactor")) {
        const tinygltf::Value& c = ext.Get("diffuseTransmissionColorFactor");
        bool valid = c.IsArray() && c.ArrayLen() == 3;
        for (size_t i = 0; valid && i < 3; ++i) valid = c.Get(int(i)).IsNumber() && std::isfinite(c.Get(int(i)).GetNumberAsDouble());
        if (valid)
            for (int i = 0; i < 3; ++i) m.transmissionColor[i] = float(std::clamp(c.Get(i).GetNumberAsDouble(), 0.0, 1.0));
        else
            warnings.push_back(where + ".diffuseTransmissionColorFactor is not three finite numbers; taken as white");
    }
    for (const char* texture : {"diffuseTransmissionTexture", "diffuseTransmissionColorTexture"})
        if (ext.Has(texture))
            warnings.push_back(where + "." + texture + " is not read: the leaf transmits its factors alone");
}

void loadMaterials(const tinygltf::Model& model, const LoadOptions& options, const std::vector<int>& imageToTexture, scene::Scene& s) {
    for (size_t mi = 0; mi < model.materials.size(); ++mi) {
        const tinygltf::Material& gm = model.materials[mi];
        const tinygltf::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;
        scene::Material m;
        m.name = gm.name;
        m.baseColor = factor4(pbr.baseColorFactor, glm::vec4(1.f));
        int gltfTexture = pbr.baseColorTexture.index;
        m.baseColorTexCoord = pbr.baseColorTexture.texCoord;
        m.baseColorTransform = textureTransformOf(pbr.baseColorTexture.extensions);
        m.metallic = std::isfinite(pbr.metallicFactor) ? float(std::clamp(pbr.metallicFactor, 0.0, 1.0)) : 1.f;
        m.roughness = std::isfinite(pbr.roughnessFactor) ? float(std::clamp(pbr.roughnessFactor, 0.0, 1.0)) : 1.f;
        m.metallicRoughnessTexture = sceneTextureOf(model, imageToTexture, pbr.metallicRoughnessTexture.index);
        m.metallicRoughnessTexCoord = pbr.metallicRoughnessTexture.texCoord;
        m.normalTexture = sceneTextureOf(model, imageToTexture, gm.normalTexture.index);
        m.normalTexCoord = gm.normalTexture.texCoord;
        m.normalScale = std::isfinite(gm.normalTexture.scale) ? float(gm.normalTexture.scale) : 1.f;
        if (auto it = gm.extensions.find("KHR_materials_pbrSpecularGlossiness"); it != gm.extensions.end() && it->second.IsObject()) {
            const tinygltf::Value& sg = it->second;
            if (sg.Has("diffuseFactor")) m.baseColor = valueVec4(sg.Get("diffuseFactor"), m.baseColor);
            if (sg.Has("diffuseTexture")) {
                const tinygltf::Value& info = sg.Get("diffuseTexture");
                gltfTexture = textureIndexOf(info);
                m.baseColorTexCoord = info.Has("texCoord") && info.Get("texCoord").IsNumber() ? int(info.Get("texCoord").GetNumberAsDouble()) : 0;
                tinygltf::ExtensionMap ext;
                if (info.Has("extensions") && info.Get("extensions").IsObject())
                    for (const std::string& key : info.Get("extensions").Keys()) ext[key] = info.Get("extensions").Get(key);
                m.baseColorTransform = textureTransformOf(ext);
            }
            // A specular-glossiness material is a dielectric: no metal, roughness = 1 - glossiness.
            m.metallic = 0.f;
            const double gloss = sg.Has("glossinessFactor") && sg.Get("glossinessFactor").IsNumber() ? sg.Get("glossinessFactor").GetNumberAsDouble() : 1.0;
            m.roughness = std::isfinite(gloss) ? float(std::clamp(1.0 - gloss, 0.0, 1.0)) : 0.f;
        }
        if (m.baseColorTransform.texCoord >= 0) m.baseColorTexCoord = m.baseColorTransform.texCoord;
        if (gm.alphaMode == "MASK")
            m.alphaMode = AlphaMode::Mask;
        else if (gm.alphaMode == "BLEND")
            m.alphaMode = AlphaMode::Blend;
        m.alphaCutoff = std::isfinite(gm.alphaCutoff) ? float(std::clamp(gm.alphaCutoff, 0.0, 1.0)) : 0.5f;
        m.doubleSided = gm.doubleSided;
        m.transparency = std::clamp(std::isfinite(options.defaultLeafTransparency) ? options.defaultLeafTransparency : 0.3f, 0.f, 1.f);
        if (auto it = gm.extensions.find("KHR_materials_diffuse_transmission"); it != gm.extensions.end())
            readDiffuseTransmission(it->second, gm.name, m, s.warnings);
        m.hasSpecularTransmission = gm.extensions.count("KHR_materials_transmission") != 0;
        m.hasVolume = gm.extensions.count("KHR_materials_volume") != 0;
        if (gltfTexture >= 0) {
            m.baseColorTexture = sceneTextureOf(model, imageToTexture, gltfTexture);
            if (m.baseColorTexture < 0 && options.loadTextures)
                s.warnings.push_back("material '" + gm.name + "': base colour texture " + std::to_string(gltfTexture) +
                                     " is unavailable; the material is untextured");
        }
        if (gm.normalTexture.index >= 0 && m.normalTexture < 0 && options.loadTextures)
            s.warnings.push_back("material '" + gm.name + "': normal texture " + std::to_string(gm.normalTexture.index) +
                                 " is unavailable; the material has no normal map");
        s.materials.push_back(m);
    }
}

void readVec3s(const AccessorView& v, std::vector<glm::vec3>& out) {
    out.resize(v.count);
    for (size_t i = 0; i < v.count; ++i) {
        const float x = float(v.component(i, 0));
        out[i] = v.components >= 3 ? glm::vec3(x, float(v.component(i, 1)), float(v.component(i, 2))) : glm::vec3(x);
    }
}

// One primitive being read: the model, where it sits in the file, and its vertex count.
struct PrimitiveSource {
    const tinygltf::Model& model;
    const tinygltf::Primitive& gp;
    const json& document;          // the file's JSON (extras), may be null
    std::string label;             // "mesh 'x' primitive 1" for messages
    std::string path;              // "meshes[0].primitives[1]"
    size_t vertexCount = 0;

    int attribute(const char* name) const {
        auto it = gp.attributes.find(name);
        return it == gp.attributes.end() ? -1 : it->second;
    }
    // The attribute's accessor, checked to have one element per vertex; base == null when absent.
    AccessorView view(const char* name) const {
        const int a = attribute(name);
        if (a < 0) return {};
        AccessorView v = viewAccessor(model, a, path + ".attributes." + name);
        if (v.count != vertexCount)
            throw LoadError{label + ": " + name + " has " + std::to_string(v.count) + " elements but POSITION has " + std::to_string(vertexCount)};
        return v;
    }
    // meshes[m].primitives[p].extras.canopy of the file's JSON, or null.
    const json* extras(int meshIndex, int primIndex) const;
};

// object[key], or null when `object` is no object or has no such member.
const json* member(const json* object, const char* key) {
    if (!object || !object->is_object()) return nullptr;
    const auto it = object->find(key);
    return it == object->end() ? nullptr : &*it;
}
const json* element(const json* array, int index) {
    return array && array->is_array() && index >= 0 && size_t(index) < array->size() ? &(*array)[size_t(index)] : nullptr;
}

const json* PrimitiveSource::extras(int meshIndex, int primIndex) const {
    const json* prim = element(member(element(member(&document, "meshes"), meshIndex), "primitives"), primIndex);
    const json* canopy = member(member(prim, "extras"), "canopy");
    return canopy && canopy->is_object() ? canopy : nullptr;
}

// The record a Canopy-written COLOR_0 carries (accessors[i].extras.canopy), null otherwise.
const json* colorRecordOf(const json& document, int accessor) {
    const json* record = member(member(element(member(&document, "accessors"), accessor), "extras"), "canopy");
    return record && record->is_object() ? record : nullptr;
}

// The scale a Canopy-written COLOR_0 was divided by (accessors[i].extras.canopy.scale), 1 otherwise.
float colorScaleOf(const json& document, int accessor) {
    const json* scale = member(colorRecordOf(document, accessor), "scale");
    return scale && scale->is_number() && std::isfinite(scale->get<double>()) && scale->get<double>() > 0 ? float(scale->get<double>()) : 1.f;
}

void readPositions(const PrimitiveSource& src, const AccessorView& pos, const glm::dmat4& world, scene::Primitive& p) {
    p.positions.resize(src.vertexCount);
    for (size_t i = 0; i < src.vertexCount; ++i) {
        const glm::dvec3 local(pos.component(i, 0), pos.component(i, 1), pos.component(i, 2));
        if (!std::isfinite(local.x) || !std::isfinite(local.y) || !std::isfinite(local.z))
            throw LoadError{src.label + ": vertex " + std::to_string(i) + " has a non-finite (NaN/Inf) position"};
        const glm::dvec4 w = world * glm::dvec4(local, 1.0);
        p.positions[i] = glm::vec3(w);
        if (!std::isfinite(p.positions[i].x) || !std::isfinite(p.positions[i].y) || !std::isfinite(p.positions[i].z))
            throw LoadError{src.label + ": vertex " + std::to_string(i) + " is non-finite after the node transform"};
    }
}

std::vector<glm::vec2> readTexcoords(const PrimitiveSource& src, const char* name, std::vector<std::string>& warnings) {
    const AccessorView v = src.view(name);
    std::vector<glm::vec2> out;
    if (src.attribute(name) < 0) return out;
    out.resize(src.vertexCount);
    bool bad = false;
    for (size_t i = 0; i < src.vertexCount; ++i) {
        glm::vec2 uv(float(v.component(i, 0)), v.components > 1 ? float(v.component(i, 1)) : 0.f);
        if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0.f), bad = true;
        out[i] = uv;
    }
    if (bad) warnings.push_back(src.label + ": non-finite " + name + " values were replaced by 0");
    return out;
}

// NORMAL by the inverse transpose, TANGENT by the matrix itself (it lies in the surface); a mirror
// flips the tangent frame's handedness.
void readNormalsAndTangents(const PrimitiveSource& src, const glm::dmat4& world, scene::Primitive& p) {
    const glm::dmat3 linear(world);
    const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
    if (src.attribute("NORMAL") >= 0) {
        const AccessorView v = src.view("NORMAL");
        p.normals.resize(src.vertexCount);
        for (size_t i = 0; i < src.vertexCount; ++i) {
            const glm::dvec3 n = normalMatrix * glm::dvec3(v.component(i, 0), v.component(i, 1), v.component(i, 2));
            const double len = glm::length(n);
            p.normals[i] = len > 1e-20 && std::isfinite(len) ? glm::vec3(n / len) : glm::vec3(0.f, 1.f, 0.f);
        }
    }
    if (src.attribute("TANGENT") >= 0) {
        const AccessorView v = src.view("TANGENT");
        if (v.components != 4) throw LoadError{src.label + ": TANGENT is not VEC4"};
        const double mirror = glm::determinant(linear) < 0.0 ? -1.0 : 1.0;
        p.tangents.resize(src.vertexCount);
        for (size_t i = 0; i < src.vertexCount; ++i) {
            const glm::dvec3 t = linear * glm::dvec3(v.component(i, 0), v.component(i, 1), v.component(i, 2));
            const double len = glm::length(t);
            const double w = v.component(i, 3) < 0.0 ? -mirror : mirror;
            p.tangents[i] = glm::vec4(len > 1e-20 && std::isfinite(len) ? glm::vec3(t / len) : glm::vec3(1.f, 0.f, 0.f), float(w));
        }
    }
}

// _LEAF_ID, COLOR_0 and the baked attributes (_CANOPY_AO, _CANOPY_AO_BACK, _CANOPY_VISIBILITY).
void readExtraAttributes(const PrimitiveSource& src, scene::Primitive& p, bool* hadLeafIds) {
    const size_t n = src.vertexCount;
    if (src.attribute("COLOR_0") >= 0) {
        const AccessorView v = src.view("COLOR_0");
        p.colors.resize(n);
        for (size_t i = 0; i < n; ++i) {
            glm::vec4 c(1.f);
            for (int k = 0; k < std::min(v.components, 4); ++k) c[k] = float(v.component(i, k));
            p.colors[i] = c;
        }
        // Canopy's own display copy of the front ambient (gltf_io.cpp writeBakedAttributes): an accessor
        // with extras.canopy, or an older file's COLOR_0 beside _CANOPY_AO_BACK without _CANOPY_AO.
        p.colorsFromBake = colorRecordOf(src.document, src.attribute("COLOR_0")) != nullptr ||
                           (src.attribute("_CANOPY_AO_BACK") >= 0 && src.attribute("_CANOPY_AO") < 0);
    }
    if (src.attribute("_LEAF_ID") >= 0) {
        const AccessorView v = src.view("_LEAF_ID");
        p.leafIds.resize(n);
        for (size_t i = 0; i < n; ++i) p.leafIds[i] = v.integer(i);
        *hadLeafIds = true;
    }
    if (src.attribute("_CANOPY_AO") >= 0) {
        readVec3s(src.view("_CANOPY_AO"), p.ambientFront);
    } else if (src.attribute("_CANOPY_AO_BACK") >= 0 && src.attribute("COLOR_0") >= 0) {
        // Older Canopy files keep the front term in COLOR_0 only (divided by a recorded scale, if any).
        const float scale = colorScaleOf(src.document, src.attribute("COLOR_0"));
        p.ambientFront.resize(n);
        for (size_t i = 0; i < n; ++i) p.ambientFront[i] = glm::vec3(p.colors[i]) * scale;
    }
    if (src.attribute("_CANOPY_AO_BACK") >= 0) readVec3s(src.view("_CANOPY_AO_BACK"), p.ambientBack);
    if (src.attribute("_CANOPY_VISIBILITY") >= 0) {
        const AccessorView v = src.view("_CANOPY_VISIBILITY");
        p.visibility.resize(n);
        for (size_t i = 0; i < n; ++i) p.visibility[i] = glm::vec2(float(v.component(i, 0)), v.components > 1 ? float(v.component(i, 1)) : 0.f);
    }
}

// Indices (or the implicit 0..n-1 of a non-indexed primitive), range-checked.
void readIndices(const PrimitiveSource& src, scene::Primitive& p, std::vector<std::string>& warnings) {
    if (src.gp.indices >= 0) {
        const AccessorView v = viewAccessor(src.model, src.gp.indices, src.path + ".indices");
        if (v.components != 1 || (v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                  v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                  v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
            throw LoadError{src.label + ": indices must be SCALAR unsigned byte/short/int"};
        p.indices.resize(v.count);
        for (size_t i = 0; i < v.count; ++i) {
            const uint32_t idx = v.integer(i);
            if (idx >= src.vertexCount)
                throw LoadError{src.label + ": index " + std::to_string(idx) + " at position " + std::to_string(i) + " is out of range (" +
                                std::to_string(src.vertexCount) + " vertices)"};
            p.indices[i] = idx;
        }
    } else {
        p.indices.resize(src.vertexCount);
        for (size_t i = 0; i < src.vertexCount; ++i) p.indices[i] = uint32_t(i);
    }
    if (p.indices.size() % 3 != 0) {
        warnings.push_back(src.label + ": index count " + std::to_string(p.indices.size()) + " is not a multiple of 3; the rest is dropped");
        p.indices.resize(p.indices.size() / 3 * 3);
    }
}

void loadPrimitive(const tinygltf::Model& model, const json& document, const Instance& inst, int meshIndex, int primIndex,
                   int defaultMaterial, scene::Scene& s, bool* hadLeafIds, size_t* flattened) {
    const tinygltf::Mesh& mesh = model.meshes[size_t(meshIndex)];
    const tinygltf::Primitive& gp = mesh.primitives[size_t(primIndex)];
    if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != -1) return;  // named in the "not supported" warning
    const std::string meshName = mesh.name.empty() ? model.nodes[size_t(inst.node)].name : mesh.name;
    PrimitiveSource src{model, gp, document, "mesh '" + meshName + "' primitive " + std::to_string(primIndex),
                        "meshes[" + std::to_string(meshIndex) + "].primitives[" + std::to_string(primIndex) + "]", 0};
    const int positionAccessor = src.attribute("POSITION");
    if (positionAccessor < 0) throw LoadError{src.label + ": missing POSITION attribute"};
    const AccessorView pos = viewAccessor(model, positionAccessor, src.path + ".attributes.POSITION");
    if (pos.components != 3) throw LoadError{src.label + ": POSITION is not VEC3"};
    src.vertexCount = pos.count;
    if (src.vertexCount >= (size_t(1) << 32)) throw LoadError{src.label + ": too many vertices"};
    const auto countFlattened = [&](size_t n) {
        *flattened += n;
        if (*flattened > kMaxSceneVertices)
            throw LoadError{src.label + ": the flattened scene exceeds " + std::to_string(kMaxSceneVertices) +
                            " vertices and indices (too many node instances of large meshes)"};
    };
    countFlattened(src.vertexCount);  // indices are counted once their accessor is checked

    scene::Primitive p;
    p.name = meshName + " / " + std::to_string(primIndex);
    p.gltfMesh = meshIndex;
    p.gltfPrimitive = primIndex;
    p.gltfNode = inst.node;
    p.gltfInstance = inst.instance;
    p.world = glm::mat4(inst.world);
    p.material = gp.material >= 0 && size_t(gp.material) < model.materials.size() ? gp.material : defaultMaterial;
    if (const json* recorded = src.extras(meshIndex, primIndex)) {
        const json* c = member(recorded, "class");
        const json* reason = member(recorded, "reason");
        for (SurfaceClass k : {SurfaceClass::Foliage, SurfaceClass::Occluder, SurfaceClass::Receiver})
            if (c && c->is_string() && c->get<std::string>() == scene::surfaceClassName(k)) p.recordedClass = int(k);
        if (p.recordedClass >= 0 && reason && reason->is_string()) p.classReason = reason->get<std::string>();
    }
    readPositions(src, pos, inst.world, p);
    readNormalsAndTangents(src, inst.world, p);
    p.texcoords = readTexcoords(src, "TEXCOORD_0", s.warnings);
    p.texcoords1 = readTexcoords(src, "TEXCOORD_1", s.warnings);
    readExtraAttributes(src, p, hadLeafIds);
    readIndices(src, p, s.warnings);
    countFlattened(p.indices.size());
    // A mirroring transform turns counter-clockwise into clockwise: restore CCW = front.
    if (glm::determinant(glm::dmat3(inst.world)) < 0.0)
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) std::swap(p.indices[t + 1], p.indices[t + 2]);
    const scene::Material* material = p.material >= 0 ? &s.materials[size_t(p.material)] : nullptr;
    if (material && material->normalTexture >= 0 && p.tangents.empty()) scene::generateTangents(p, material->normalTexCoord);
    s.primitives.push_back(std::move(p));
}

// ---------------------------------------------------------------------------------------------
// Instances: flattened, or kept as instance sets (LoadOptions::keepInstances)
// ---------------------------------------------------------------------------------------------

// True when b_i = a_i * r for every instance i, r = a_0^-1 b_0 (the sets move together).
bool placedAlike(const std::vector<glm::mat4>& a, const std::vector<glm::mat4>& b, glm::dmat4* r) {
    if (a.size() != b.size() || a.empty()) return false;
    *r = glm::inverse(glm::dmat4(a[0])) * glm::dmat4(b[0]);
    for (size_t i = 0; i < a.size(); ++i) {
        const glm::dmat4 expected = glm::dmat4(a[i]) * *r, actual(b[i]);
        for (int k = 0; k < 16; ++k) {
            const double e = expected[k / 4][k % 4], v = actual[k / 4][k % 4];
            if (!(std::abs(e - v) <= 1e-4 * (1.0 + std::abs(v)))) return false;
        }
    }
    return true;
}

// What the primitives are read into, shared by both ways of loading.
struct LoadTarget {
    const tinygltf::Model& model;
    const json& document;
    int defaultMaterial = -1;
    scene::Scene& s;
    bool hadLeafIds = false;
    size_t flattened = 0;  // vertices + indices of every primitive so far (kMaxSceneVertices)

    void loadMesh(const Instance& inst) {
        const int meshIndex = model.nodes[size_t(inst.node)].mesh;
        for (size_t pi = 0; pi < model.meshes[size_t(meshIndex)].primitives.size(); ++pi)
            loadPrimitive(model, document, inst, meshIndex, int(pi), defaultMaterial, s, &hadLeafIds, &flattened);
    }
};

// LoadOptions::keepInstances false: one world-space copy per instance, in the walk's order. Each copy
// is a whole scene::Primitive, so the old bound on copies stays (a 200 MB file of 2^24 one-triangle
// instances would otherwise make gigabytes of them).
void loadFlattened(const NodeWalk& walk, LoadTarget& target) {
    if (walk.instances > kMaxFlattenedInstances)
        throw LoadError{"the flattened scene would have " + std::to_string(walk.instances) + " mesh instances, more than " +
                        std::to_string(kMaxFlattenedInstances) + " (load with gltf::LoadOptions::keepInstances to draw them instanced)"};
    for (const MeshNode& m : walk.meshNodes)
        for (size_t i = 0, n = walk.instancesOf(m); i < n; ++i) {
            int instance = -1;
            const glm::dmat4 world = walk.instanceWorld(m, i, &instance);
            target.loadMesh(Instance{m.node, instance, world});
        }
}

// LoadOptions::keepInstances: a mesh drawn once is read in world space; a mesh drawn twice or more
// is read ONCE, in object space (identity; the first node keeps the glTF identity a save writes
// back to), and its instances' world transforms become an instance set: nothing is flattened, so
// memory grows by a transform per instance. Meshes placed alike (the same instances, one constant
// transform between them: a tree's trunk and leaves) share one set, the later one moved into the
// first one's object space. World-space primitives come in the walk's order, then the instanced
// ones by mesh index.
void loadInstanced(const NodeWalk& walk, LoadTarget& target) {
    std::map<int, std::vector<size_t>> byMesh;  // mesh -> its MeshNodes
    std::map<int, size_t> instanceCounts;       // mesh -> its instances
    for (size_t k = 0; k < walk.meshNodes.size(); ++k) {
        const int mesh = target.model.nodes[size_t(walk.meshNodes[k].node)].mesh;
        byMesh[mesh].push_back(k);
        instanceCounts[mesh] += walk.instancesOf(walk.meshNodes[k]);
    }
    for (const MeshNode& m : walk.meshNodes)
        if (instanceCounts.at(target.model.nodes[size_t(m.node)].mesh) == 1) {
            int instance = -1;
            const glm::dmat4 world = walk.instanceWorld(m, 0, &instance);
            target.loadMesh(Instance{m.node, instance, world});
        }
    scene::Scene& s = target.s;
    for (const auto& [mesh, members] : byMesh) {
        if (instanceCounts.at(mesh) < 2) continue;
        std::vector<glm::mat4> transforms;
        transforms.reserve(instanceCounts.at(mesh));
        for (size_t k : members)
            for (size_t i = 0, n = walk.instancesOf(walk.meshNodes[k]); i < n; ++i) {
                int instance = -1;
                transforms.push_back(glm::mat4(walk.instanceWorld(walk.meshNodes[k], i, &instance)));
            }
        const size_t firstPrimitive = s.primitives.size();
        target.loadMesh(Instance{walk.meshNodes[members[0]].node, -1, glm::dmat4(1.0)});
        if (s.primitives.size() == firstPrimitive) continue;  // nothing drawable (named in the "not supported" warning)
        glm::dmat4 between(1.0);
        int set = -1;
        for (size_t k = 0; k < s.instanceSets.size() && set < 0; ++k)
            if (placedAlike(s.instanceSets[k].transforms, transforms, &between)) set = int(k);
        if (set < 0) {
            set = int(s.instanceSets.size());
            s.instanceSets.push_back({s.primitives[firstPrimitive].name, std::move(transforms)});
            between = glm::dmat4(1.0);
        }
        for (size_t p = firstPrimitive; p < s.primitives.size(); ++p) {
            if (between != glm::dmat4(1.0)) scene::transformPrimitive(s.primitives[p], between);  // into the asset's object space
            s.primitives[p].instanceSet = set;
        }
    }
}

// Scene::textures: one per decoded glTF image.
std::vector<int> loadTextures(const tinygltf::Model& model, const ImageLoadState& images, scene::Scene& s) {
    std::vector<int> imageToTexture(model.images.size(), -1);
    for (size_t i = 0; i < model.images.size(); ++i) {
        const tinygltf::Image& img = model.images[i];
        scene::Texture t;
        t.name = !img.uri.empty() ? img.uri : (!img.name.empty() ? img.name : "image " + std::to_string(i));
        if (std::find(images.undecodable.begin(), images.undecodable.end(), int(i)) != images.undecodable.end()) continue;
        if (img.image.empty()) {
            // tinygltf keeps going when an external image is missing; so do we, loudly.
            s.warnings.push_back("texture '" + t.name + "' is missing or could not be read; it is ignored");
            continue;
        }
        if (!toRgba8(img, &t)) {
            s.warnings.push_back("texture '" + t.name + "' has an unsupported pixel layout; it is ignored");
            continue;
        }
        imageToTexture[i] = int(s.textures.size());
        s.textures.push_back(std::move(t));
    }
    return imageToTexture;
}

// extras.canopy.bake of a file canopy bake wrote: name -> JSON value text.
void loadBakeSettings(const json& document, scene::Scene& s) {
    const json* bake = member(member(member(&document, "extras"), "canopy"), "bake");
    if (!bake || !bake->is_object()) return;
    for (auto it = bake->begin(); it != bake->end(); ++it) s.bakeSettings.emplace_back(it.key(), it->dump());
}

void loadInto(const std::vector<unsigned char>& bytes, const std::string& path, const LoadOptions& options, scene::Scene& s) {
    tinygltf::Model model;
    json document;
    ImageLoadState images;
    images.decode = options.loadTextures;
    images.warnings = &s.warnings;
    std::string problem;
    if (!parseModel(bytes, path, &images, &model, &s.warnings, &problem, &document)) throw LoadError{problem};
    images.encoded.clear();  // not needed when loading

    const std::vector<int> imageToTexture = options.loadTextures ? loadTextures(model, images, s) : std::vector<int>(model.images.size(), -1);
    loadMaterials(model, options, imageToTexture, s);
    int defaultMaterial = -1;
    bool needsDefault = false;
    for (const tinygltf::Mesh& m : model.meshes)
        for (const tinygltf::Primitive& p : m.primitives) needsDefault |= p.material < 0 || size_t(p.material) >= model.materials.size();
    if (needsDefault) {
        scene::Material m;
        m.name = "default";
        m.transparency = std::clamp(std::isfinite(options.defaultLeafTransparency) ? options.defaultLeafTransparency : 0.3f, 0.f, 1.f);
        defaultMaterial = int(s.materials.size());
        s.materials.push_back(m);
    }

    LoadTarget target{model, document, defaultMaterial, s};
    const NodeWalk walk = walkScene(model);
    if (options.keepInstances)
        loadInstanced(walk, target);
    else
        loadFlattened(walk, target);
    loadBakeSettings(document, s);
    scene::classifyScene(s, options.rules);
    scene::splitLeaves(s, target.hadLeafIds);
}

}  // namespace

namespace {

// Loads through `readBytes` into a fresh scene that replaces *out only on success; every failure is
// "<name>: <problem>" in *error, no exception escapes.
template <typename ReadBytes>
Result guardedLoad(const std::string& name, const LoadOptions& options, scene::Scene* out, std::string* error, ReadBytes&& readBytes) {
    return guardedCall(name, "loading", "", error, [&] {
        scene::Scene s;
        s.source = name;
        loadInto(readBytes(), name, options, s);
        *out = std::move(s);
    });
}

}  // namespace

Result loadScene(const std::string& path, const LoadOptions& options, scene::Scene* out, std::string* error) {
    if (!out) {
        if (error) *error = path + ": no output scene given";
        return Result::InvalidArgument;
    }
    return guardedLoad(path, options, out, error, [&] {
        std::vector<unsigned char> bytes;
        std::string problem;
        if (!readRegularFile(path, &bytes, &problem)) throw LoadError{problem};
        return bytes;
    });
}

Result loadSceneFromMemory(const void* data, size_t size, const std::string& name, const LoadOptions& options, scene::Scene* out,
                           std::string* error) {
    if (!out || (!data && size)) {
        if (error) *error = name + ": " + (out ? "no input bytes given" : "no output scene given");
        return Result::InvalidArgument;
    }
    return guardedLoad(name, options, out, error, [&] {
        const auto* begin = static_cast<const unsigned char*>(data);
        return std::vector<unsigned char>(begin, begin + size);
    });
}

}  // namespace canopy::gltf
