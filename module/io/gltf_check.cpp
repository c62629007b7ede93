// Checks on a glTF document's JSON before tinygltf parses it: every index range-checked with the
// JSON path it sits at, required extensions, and the one line naming what is not supported. Working
// on the raw JSON gives the exact path ("meshes[0].primitives[1].material") whatever tinygltf does
// with the value, and catches indices of features the loader otherwise never looks at.
#include "gltf_internal.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

namespace canopy::gltf::detail {

namespace {

struct IndexError {
    std::string message;
};

size_t arraySize(const json& doc, const char* name) {
    const auto it = doc.find(name);
    return it != doc.end() && it->is_array() ? it->size() : 0;
}

// A value that must be an index into an array of `size` things called `what` ("materials").
void checkIndex(const json& value, size_t size, const char* what, const std::string& path) {
    if (!value.is_number()) return;  // a wrong type is tinygltf's to report ("invalid glTF: ...")
    const double v = value.get<double>();
    if (!std::isfinite(v) || v != std::floor(v) || v < 0)
        throw IndexError{path + ": " + value.dump() + " is not a valid index (a whole number >= 0 into " + what + ")"};
    if (v >= double(size))
        throw IndexError{path + ": " + value.dump() + " is out of range (" + std::to_string(size) + " " + what + ")"};
}

void checkMember(const json& object, const char* key, size_t size, const char* what, const std::string& path) {
    if (!object.is_object()) return;
    if (const auto it = object.find(key); it != object.end()) checkIndex(*it, size, what, path + "." + key);
}

void checkEach(const json& object, const char* key, size_t size, const char* what, const std::string& path) {
    if (!object.is_object()) return;
    const auto it = object.find(key);
    if (it == object.end() || !it->is_array()) return;
    for (size_t i = 0; i < it->size(); ++i) checkIndex((*it)[i], size, what, path + "." + key + "[" + std::to_string(i) + "]");
}

// Calls f(element, "name[i]") for every element of the top-level array `name`.
template <typename F>
void forEach(const json& doc, const char* name, F&& f) {
    const auto it = doc.find(name);
    if (it == doc.end() || !it->is_array()) return;
    for (size_t i = 0; i < it->size(); ++i) f((*it)[i], std::string(name) + "[" + std::to_string(i) + "]");
}

// A textureInfo-like object ({"index": n, ...}) anywhere in a material or its extensions: every
// member whose name ends in "Texture" and that has an "index" is a texture reference.
void checkTextureRefs(const json& object, size_t textures, const std::string& path, int depth) {
    if (!object.is_object() || depth > 4) return;
    for (auto it = object.begin(); it != object.end(); ++it) {
        const std::string& key = it.key();
        const std::string at = path + "." + key;
        if (!it->is_object() || key == "extras") continue;  // extras are the application's, not glTF's
        if (key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0)
            checkMember(*it, "index", textures, "textures", at);
        else if (key == "extensions" || key == "pbrMetallicRoughness" || depth >= 1)
            checkTextureRefs(*it, textures, at, depth + 1);
    }
}

void checkNodes(const json& doc) {
    const size_t nodes = arraySize(doc, "nodes"), meshes = arraySize(doc, "meshes"), accessors = arraySize(doc, "accessors");
    forEach(doc, "scenes", [&](const json& s, const std::string& path) { checkEach(s, "nodes", nodes, "nodes", path); });
    forEach(doc, "nodes", [&](const json& n, const std::string& path) {
        checkEach(n, "children", nodes, "nodes", path);
        checkMember(n, "mesh", meshes, "meshes", path);
        checkMember(n, "skin", arraySize(doc, "skins"), "skins", path);
        checkMember(n, "camera", arraySize(doc, "cameras"), "cameras", path);
        if (!n.is_object()) return;
        const auto ext = n.find("extensions");
        if (ext == n.end() || !ext->is_object()) return;
        const auto inst = ext->find("EXT_mesh_gpu_instancing");
        if (inst == ext->end() || !inst->is_object()) return;
        const auto attrs = inst->find("attributes");
        if (attrs == inst->end() || !attrs->is_object()) return;
        for (auto a = attrs->begin(); a != attrs->end(); ++a)
            checkIndex(*a, accessors, "accessors", path + ".extensions.EXT_mesh_gpu_instancing.attributes." + a.key());
    });
    forEach(doc, "skins", [&](const json& s, const std::string& path) {
        checkEach(s, "joints", nodes, "nodes", path);
        checkMember(s, "skeleton", nodes, "nodes", path);
        checkMember(s, "inverseBindMatrices", accessors, "accessors", path);
    });
    forEach(doc, "animations", [&](const json& a, const std::string& path) {
        const size_t samplers = a.is_object() && a.contains("samplers") && a["samplers"].is_array() ? a["samplers"].size() : 0;
        if (a.is_object() && a.contains("channels") && a["channels"].is_array())
            for (size_t c = 0; c < a["channels"].size(); ++c) {
                const json& ch = a["channels"][c];
                const std::string at = path + ".channels[" + std::to_string(c) + "]";
                checkMember(ch, "sampler", samplers, "animation samplers", at);
                if (ch.is_object() && ch.contains("target")) checkMember(ch["target"], "node", nodes, "nodes", at + ".target");
            }
        if (a.is_object() && a.contains("samplers") && a["samplers"].is_array())
            for (size_t k = 0; k < a["samplers"].size(); ++k) {
                const std::string at = path + ".samplers[" + std::to_string(k) + "]";
                checkMember(a["samplers"][k], "input", accessors, "accessors", at);
                checkMember(a["samplers"][k], "output", accessors, "accessors", at);
            }
    });
}

void checkMeshes(const json& doc) {
    const size_t accessors = arraySize(doc, "accessors"), materials = arraySize(doc, "materials");
    forEach(doc, "meshes", [&](const json& m, const std::string& path) {
        if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array()) return;
        for (size_t p = 0; p < m["primitives"].size(); ++p) {
            const json& prim = m["primitives"][p];
            const std::string at = path + ".primitives[" + std::to_string(p) + "]";
            checkMember(prim, "indices", accessors, "accessors", at);
            checkMember(prim, "material", materials, "materials", at);
            if (!prim.is_object()) continue;
            if (const auto attrs = prim.find("attributes"); attrs != prim.end() && attrs->is_object())
                for (auto a = attrs->begin(); a != attrs->end(); ++a) checkIndex(*a, accessors, "accessors", at + ".attributes." + a.key());
            if (const auto targets = prim.find("targets"); targets != prim.end() && targets->is_array())
                for (size_t t = 0; t < targets->size(); ++t)
                    if ((*targets)[t].is_object())
                        for (auto a = (*targets)[t].begin(); a != (*targets)[t].end(); ++a)
                            checkIndex(*a, accessors, "accessors", at + ".targets[" + std::to_string(t) + "]." + a.key());
        }
    });
}

void checkResources(const json& doc) {
    const size_t textures = arraySize(doc, "textures"), images = arraySize(doc, "images"), samplers = arraySize(doc, "samplers");
    const size_t views = arraySize(doc, "bufferViews"), buffers = arraySize(doc, "buffers");
    forEach(doc, "materials", [&](const json& m, const std::string& path) { checkTextureRefs(m, textures, path, 0); });
    forEach(doc, "textures", [&](const json& t, const std::string& path) {
        checkMember(t, "source", images, "images", path);
        checkMember(t, "sampler", samplers, "samplers", path);
    });
    forEach(doc, "images", [&](const json& i, const std::string& path) { checkMember(i, "bufferView", views, "bufferViews", path); });
    forEach(doc, "accessors", [&](const json& a, const std::string& path) {
        checkMember(a, "bufferView", views, "bufferViews", path);
        if (!a.is_object() || !a.contains("sparse") || !a["sparse"].is_object()) return;
        for (const char* part : {"indices", "values"})
            if (a["sparse"].contains(part)) checkMember(a["sparse"][part], "bufferView", views, "bufferViews", path + ".sparse." + part);
    });
    forEach(doc, "bufferViews", [&](const json& v, const std::string& path) { checkMember(v, "buffer", buffers, "buffers", path); });
}

constexpr std::array<const char*, 7> kSupported = {
    "KHR_materials_pbrSpecularGlossiness",  // diffuse factor and texture
    "KHR_materials_diffuse_transmission",   // foliage evidence, leaf transparency
    "KHR_materials_transmission",           // foliage evidence
    "KHR_materials_volume",                 // foliage evidence
    "KHR_texture_transform",                // base colour, normal and metallic-roughness references
    "EXT_mesh_gpu_instancing",              // instances expanded
    "KHR_mesh_quantization",                // any component type is read, normalised or not
};

// Texture references of a material (any member ending in "Texture", also inside extensions) whose
// texCoord is 2 or more: the loader reads TEXCOORD_0 and TEXCOORD_1 only.
size_t highTexCoords(const json& object, int depth) {
    if (!object.is_object() || depth > 4) return 0;
    size_t n = 0;
    for (auto it = object.begin(); it != object.end(); ++it) {
        if (!it->is_object() || it.key() == "extras") continue;
        const std::string& key = it.key();
        if (key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0)
            n += it->contains("texCoord") && (*it)["texCoord"].is_number() && (*it)["texCoord"].get<double>() >= 2;
        else
            n += highTexCoords(*it, depth + 1);
    }
    return n;
}

// "a, b, c and 4 more" from a list of names.
std::string someOf(const std::vector<std::string>& names) {
    std::string out;
    for (size_t i = 0; i < names.size() && i < 3; ++i) out += (i ? ", " : "") + names[i];
    if (names.size() > 3) out += " and " + std::to_string(names.size() - 3) + " more";
    return out;
}

const char* modeName(int mode) {
    static const char* names[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP", "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"};
    return mode >= 0 && mode < 7 ? names[mode] : "unknown";
}

}  // namespace

std::string checkIndices(const json& document) {
    if (!document.is_object()) return "";
    try {
        if (const auto it = document.find("scene"); it != document.end()) checkIndex(*it, arraySize(document, "scenes"), "scenes", "scene");
        checkNodes(document);
        checkMeshes(document);
        checkResources(document);
    } catch (const IndexError& e) {
        return e.message;
    }
    return "";
}

bool extensionSupported(const std::string& name) {
    for (const char* s : kSupported)
        if (name == s) return true;
    return false;
}

std::string unsupportedRequiredExtension(const json& document) {
    if (!document.is_object() || !document.contains("extensionsRequired") || !document["extensionsRequired"].is_array()) return "";
    for (const json& e : document["extensionsRequired"])
        if (e.is_string() && !extensionSupported(e.get<std::string>())) return e.get<std::string>();
    return "";
}

std::string unsupportedFeatures(const json& doc) {
    if (!doc.is_object()) return "";
    std::vector<std::string> parts;
    if (doc.contains("extensionsUsed") && doc["extensionsUsed"].is_array())
        for (const json& e : doc["extensionsUsed"])
            if (e.is_string() && !extensionSupported(e.get<std::string>())) parts.push_back("extension " + e.get<std::string>());
    std::map<std::string, size_t> materialFeatures;
    forEach(doc, "materials", [&](const json& m, const std::string&) {
        if (!m.is_object()) return;
        if (m.contains("emissiveTexture") || (m.contains("emissiveFactor") && m["emissiveFactor"] != json::array({0, 0, 0})))
            materialFeatures["emission"]++;
        if (m.contains("occlusionTexture")) materialFeatures["occlusion textures"]++;
        if (highTexCoords(m, 0)) materialFeatures["textures on TEXCOORD_2 or above"]++;
    });
    for (const auto& [what, count] : materialFeatures) parts.push_back(what + " (" + std::to_string(count) + " materials)");
    std::vector<std::string> modes, targets, skinned, attributes;
    forEach(doc, "meshes", [&](const json& m, const std::string& path) {
        if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array()) return;
        const std::string meshName = m.contains("name") && m["name"].is_string() ? "'" + m["name"].get<std::string>() + "'" : path;
        for (size_t p = 0; p < m["primitives"].size(); ++p) {
            const json& prim = m["primitives"][p];
            if (!prim.is_object()) continue;
            const std::string label = "mesh " + meshName + " primitive " + std::to_string(p);
            const int mode = prim.contains("mode") && prim["mode"].is_number_integer() ? prim["mode"].get<int>() : 4;
            if (mode != 4) modes.push_back(std::string(modeName(mode)) + " in " + label);
            if (prim.contains("targets")) targets.push_back(label);
            if (!prim.contains("attributes") || !prim["attributes"].is_object()) continue;
            for (auto a = prim["attributes"].begin(); a != prim["attributes"].end(); ++a) {
                const std::string& n = a.key();
                if (n.rfind("JOINTS_", 0) == 0 || n.rfind("WEIGHTS_", 0) == 0) {
                    if (skinned.empty() || skinned.back() != label) skinned.push_back(label);
                } else if (n != "POSITION" && n != "NORMAL" && n != "TANGENT" && n != "TEXCOORD_0" && n != "TEXCOORD_1" && n != "COLOR_0" &&
                           n[0] != '_') {
                    if (std::find(attributes.begin(), attributes.end(), n) == attributes.end()) attributes.push_back(n);
                }
            }
        }
    });
    if (!modes.empty()) parts.push_back("primitive modes other than TRIANGLES, skipped (" + someOf(modes) + ")");
    if (!targets.empty()) parts.push_back("morph targets (" + someOf(targets) + ")");
    if (!skinned.empty()) parts.push_back("skinning (" + someOf(skinned) + ")");
    if (!attributes.empty()) parts.push_back("attributes " + someOf(attributes));
    for (const char* what : {"animations", "skins", "cameras"})
        if (const size_t n = arraySize(doc, what)) parts.push_back(std::string(what) + " (" + std::to_string(n) + ")");
    if (const size_t n = arraySize(doc, "scenes"); n > 1) parts.push_back("scenes other than the default (" + std::to_string(n - 1) + ")");
    size_t clamped = 0;
    forEach(doc, "samplers", [&](const json& s, const std::string&) {
        if (!s.is_object()) return;
        for (const char* wrap : {"wrapS", "wrapT"})
            if (s.contains(wrap) && s[wrap] != json(10497)) {
                ++clamped;
                return;
            }
    });
    if (clamped) parts.push_back("sampler wrap modes other than REPEAT (" + std::to_string(clamped) + " samplers)");
    std::string line;
    for (size_t i = 0; i < parts.size(); ++i) line += (i ? "; " : "") + parts[i];
    return line;
}

}  // namespace canopy::gltf::detail
