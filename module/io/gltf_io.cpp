// glTF 2.0 export of a baked scene (canopy::gltf::saveScene): the input re-read, the baked
// attributes and the records added, written as .glb or as .gltf with its .bin and images beside it
// (docs/assets.md, "The baked file"). Loading (loadScene): gltf_load.cpp; reading and checking: gltf_read.cpp.
#include <canopy/atomic_file.h>
#include <canopy/gltf.h>

#include "gltf_internal.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace canopy::gltf {

using namespace detail;
using scene::SurfaceClass;

namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Saving
// ---------------------------------------------------------------------------------------------

void alignBuffer(std::vector<unsigned char>& data) {
    while (data.size() % 4 != 0) data.push_back(0);
}

int appendBufferView(tinygltf::Model& model, const void* bytes, size_t size, size_t stride, int target) {
    std::vector<unsigned char>& data = model.buffers[0].data;
    alignBuffer(data);
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = data.size();
    bv.byteLength = size;
    bv.byteStride = stride;
    bv.target = target;
    const auto* b = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), b, b + size);
    alignBuffer(data);
    model.bufferViews.push_back(bv);
    return int(model.bufferViews.size() - 1);
}

template <typename Vec>
int appendFloatAccessor(tinygltf::Model& model, const std::vector<Vec>& values, int type, const std::string& name) {
    constexpr int n = Vec::length();
    std::vector<float> flat(values.size() * size_t(n));
    for (size_t i = 0; i < values.size(); ++i)
        for (int k = 0; k < n; ++k) flat[i * size_t(n) + size_t(k)] = values[i][k];
    tinygltf::Accessor a;
    a.name = name;
    a.bufferView = appendBufferView(model, flat.data(), flat.size() * sizeof(float), sizeof(float) * size_t(n), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.byteOffset = 0;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = values.size();
    a.type = type;
    a.minValues.assign(size_t(n), INFINITY);
    a.maxValues.assign(size_t(n), -INFINITY);
    for (size_t i = 0; i < values.size(); ++i)
        for (int k = 0; k < n; ++k) {
            a.minValues[size_t(k)] = std::min(a.minValues[size_t(k)], double(values[i][k]));
            a.maxValues[size_t(k)] = std::max(a.maxValues[size_t(k)], double(values[i][k]));
        }
    if (values.empty()) a.minValues.clear(), a.maxValues.clear();
    model.accessors.push_back(a);
    return int(model.accessors.size() - 1);
}

std::string mimeOf(const std::vector<unsigned char>& bytes, const std::string& fallback) {
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), "\x89PNG", 4) == 0) return "image/png";
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8) return "image/jpeg";
    return fallback.empty() ? "image/png" : fallback;
}

// True for an image URI that names a file inside the glTF's folder (no scheme, not absolute, no "..").
bool isLocalRelativeUri(const std::string& uri) {
    if (uri.empty() || uri.find(':') != std::string::npos || uri[0] == '/' || uri[0] == '\\') return false;
    for (const fs::path& part : fs::path(uri))
        if (part == "..") return false;
    return true;
}

// %XX decoding of a URI path (glTF URIs are RFC 3986).
std::string uriDecode(const std::string& uri) {
    std::string out;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            out.push_back(char(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            out.push_back(uri[i]);
        }
    }
    return out;
}

std::string uriEncode(const std::string& name) {
    std::string out;
    for (unsigned char c : name) {
        if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~') {
            out.push_back(char(c));
        } else {
            char b[4];
            std::snprintf(b, sizeof b, "%%%02X", unsigned(c));
            out += b;
        }
    }
    return out;
}

// Everything into buffer 0 (a GLB has one BIN chunk; a .gltf one .bin file). Images go into it too,
// except, with `keepExternalImages`, those the input keeps as files beside it: they keep their URIs
// and are listed in `external` (image index) to be copied beside the output.
void consolidateBuffers(tinygltf::Model& model, const ImageLoadState& images, bool keepExternalImages, std::vector<int>* external) {
    if (model.buffers.empty()) model.buffers.emplace_back();
    std::vector<size_t> offsets(model.buffers.size(), 0);
    for (size_t b = 1; b < model.buffers.size(); ++b) {
        alignBuffer(model.buffers[0].data);
        offsets[b] = model.buffers[0].data.size();
        model.buffers[0].data.insert(model.buffers[0].data.end(), model.buffers[b].data.begin(), model.buffers[b].data.end());
    }
    for (tinygltf::BufferView& bv : model.bufferViews) {
        if (bv.buffer > 0 && size_t(bv.buffer) < offsets.size()) {
            bv.byteOffset += offsets[size_t(bv.buffer)];
            bv.buffer = 0;
        }
    }
    model.buffers.resize(1);
    model.buffers[0].uri.clear();
    for (size_t i = 0; i < model.images.size(); ++i) {
        tinygltf::Image& img = model.images[i];
        img.image.clear();
        if (img.bufferView >= 0) continue;  // already inside a buffer
        auto it = images.encoded.find(int(i));
        if (it == images.encoded.end()) continue;  // missing on input: keep its URI
        if (keepExternalImages && isLocalRelativeUri(img.uri)) {
            external->push_back(int(i));
            continue;
        }
        img.bufferView = appendBufferView(model, it->second.data(), it->second.size(), 0, 0);
        img.mimeType = mimeOf(it->second, img.mimeType);
        img.uri.clear();
    }
}

void ensurePositionBounds(tinygltf::Model& model, const std::string& label) {
    for (tinygltf::Mesh& mesh : model.meshes)
        for (tinygltf::Primitive& p : mesh.primitives) {
            auto it = p.attributes.find("POSITION");
            if (it == p.attributes.end() || it->second < 0 || size_t(it->second) >= model.accessors.size()) continue;
            tinygltf::Accessor& a = model.accessors[size_t(it->second)];
            if (a.minValues.size() == 3 && a.maxValues.size() == 3) continue;
            const AccessorView v = viewAccessor(model, it->second, label + " POSITION");
            a.minValues.assign(3, INFINITY);
            a.maxValues.assign(3, -INFINITY);
            for (size_t i = 0; i < v.count; ++i)
                for (int k = 0; k < 3; ++k) {
                    a.minValues[size_t(k)] = std::min(a.minValues[size_t(k)], double(float(v.component(i, k))));
                    a.maxValues[size_t(k)] = std::max(a.maxValues[size_t(k)], double(float(v.component(i, k))));
                }
            if (v.count == 0) a.minValues.clear(), a.maxValues.clear();
        }
}

std::string lowerExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

// ---- what the saved file records ----

tinygltf::Value toValue(const json& j) {
    if (j.is_boolean()) return tinygltf::Value(j.get<bool>());
    if (j.is_number_integer()) return tinygltf::Value(int(j.get<int64_t>()));
    if (j.is_number()) return tinygltf::Value(j.get<double>());
    if (j.is_string()) return tinygltf::Value(j.get<std::string>());
    if (j.is_array()) {
        tinygltf::Value::Array a;
        for (const json& e : j) a.push_back(toValue(e));
        return tinygltf::Value(a);
    }
    if (j.is_object()) {
        tinygltf::Value::Object o;
        for (auto it = j.begin(); it != j.end(); ++it) o[it.key()] = toValue(*it);
        return tinygltf::Value(o);
    }
    return tinygltf::Value();
}

// extras[key] = value on a glTF object's extras, keeping the others; extras that are not an object
// (glTF allows any JSON) are left as they are and false is returned.
bool setExtra(tinygltf::Value& extras, const std::string& key, tinygltf::Value value) {
    if (extras.Type() == tinygltf::NULL_TYPE) extras = tinygltf::Value(tinygltf::Value::Object());
    if (!extras.IsObject()) return false;
    tinygltf::Value::Object o = extras.Get<tinygltf::Value::Object>();
    o[key] = std::move(value);
    extras = tinygltf::Value(o);
    return true;
}

std::string canopyVersion() {
    return std::to_string(CANOPY_VERSION_MAJOR) + "." + std::to_string(CANOPY_VERSION_MINOR) + "." + std::to_string(CANOPY_VERSION_PATCH);
}

// Each primitive's class and reason (its first instance decides; instances share one class).
void recordClassification(tinygltf::Model& model, const scene::Scene& s) {
    std::map<std::pair<int, int>, bool> done;
    for (const scene::Primitive& p : s.primitives) {
        if (p.gltfMesh < 0 || size_t(p.gltfMesh) >= model.meshes.size() || p.gltfPrimitive < 0 ||
            size_t(p.gltfPrimitive) >= model.meshes[size_t(p.gltfMesh)].primitives.size() || done[{p.gltfMesh, p.gltfPrimitive}])
            continue;
        done[{p.gltfMesh, p.gltfPrimitive}] = true;
        tinygltf::Value::Object record;
        record["class"] = tinygltf::Value(std::string(scene::surfaceClassName(p.surface)));
        if (!p.classReason.empty()) record["reason"] = tinygltf::Value(p.classReason);
        setExtra(model.meshes[size_t(p.gltfMesh)].primitives[size_t(p.gltfPrimitive)].extras, "canopy", tinygltf::Value(record));
    }
}

void recordFile(tinygltf::Model& model, const SaveOptions& options) {
    const std::string generator = "Canopy " + canopyVersion();
    model.asset.generator = model.asset.generator.empty() || model.asset.generator.rfind("Canopy ", 0) == 0
                                ? generator
                                : generator + " (from " + model.asset.generator + ")";
    tinygltf::Value::Object bake;
    for (const auto& [name, text] : options.bakeSettings) {
        const json parsed = json::parse(text, nullptr, /*allow_exceptions*/ false);
        bake[name] = parsed.is_discarded() ? tinygltf::Value(text) : toValue(parsed);
    }
    tinygltf::Value::Object canopy;
    canopy["generator"] = tinygltf::Value(generator);
    canopy["layout"] = tinygltf::Value(std::string("docs/assets.md, 'The baked file'"));
    canopy["bake"] = tinygltf::Value(bake);
    setExtra(model.extras, "canopy", tinygltf::Value(canopy));
}

// ---- which mesh every baked instance writes into ----

// Key of one baked instance: (input mesh, node, EXT_mesh_gpu_instancing instance or -1).
using InstanceKey = std::tuple<int, int, int>;

bool hasBake(const scene::Primitive& p) {
    return p.surface == SurfaceClass::Foliage && !(p.ambientFront.empty() && p.ambientBack.empty() && p.visibility.empty());
}

// A mesh drawn by several nodes has one set of vertex attributes, but every instance sits elsewhere in
// the crown and bakes to its own values. The first instance keeps the mesh; every further one gets its
// own copy (its primitives share the input's accessors, only the baked attributes differ). A node reached
// twice through a shared parent (a DAG) is one node in the file: its first instance wins. A node with
// EXT_mesh_gpu_instancing becomes a parent of one child node per instance (its TRS), each with its mesh.
std::map<InstanceKey, int> assignMeshes(tinygltf::Model& model, const scene::Scene& s) {
    std::map<InstanceKey, int> meshOf;
    std::map<int, bool> meshTaken;
    std::map<int, std::vector<tinygltf::Node>> instancedNodes;  // node -> its instances' TRS
    for (const scene::Primitive& p : s.primitives) {
        if (!hasBake(p)) continue;
        if (p.gltfMesh < 0 || size_t(p.gltfMesh) >= model.meshes.size() || p.gltfPrimitive < 0 ||
            size_t(p.gltfPrimitive) >= model.meshes[size_t(p.gltfMesh)].primitives.size() || p.gltfNode < 0 ||
            size_t(p.gltfNode) >= model.nodes.size() || model.nodes[size_t(p.gltfNode)].mesh != p.gltfMesh)
            throw LoadError{"primitive '" + p.name + "' does not come from this glTF file"};
        const InstanceKey key{p.gltfMesh, p.gltfNode, p.gltfInstance};
        if (meshOf.count(key)) continue;
        int mesh = p.gltfMesh;
        if (meshTaken[p.gltfMesh]) {
            tinygltf::Mesh copy = model.meshes[size_t(p.gltfMesh)];
            // Appended piece by piece: `const char* + std::string` makes GCC 12 at -O3 warn -Wrestrict inside
            // libstdc++'s insert, a false positive (GCC bug 105329).
            if (!copy.name.empty()) copy.name += ' ';
            copy.name += "(node ";
            copy.name += std::to_string(p.gltfNode);
            if (p.gltfInstance >= 0) {
                copy.name += " instance ";
                copy.name += std::to_string(p.gltfInstance);
            }
            copy.name += ')';
            model.meshes.push_back(std::move(copy));
            mesh = int(model.meshes.size() - 1);
        }
        meshTaken[p.gltfMesh] = true;
        meshOf[key] = mesh;
        if (p.gltfInstance < 0) {
            model.nodes[size_t(p.gltfNode)].mesh = mesh;
            continue;
        }
        auto [it, inserted] = instancedNodes.try_emplace(p.gltfNode);
        if (inserted) it->second = gpuInstances(model, p.gltfNode);
        if (size_t(p.gltfInstance) >= it->second.size())
            throw LoadError{"primitive '" + p.name + "' names an instance the file does not have"};
        tinygltf::Node child = it->second[size_t(p.gltfInstance)];
        if (child.rotation.size() == 4) {  // normalised integer quaternions are not exactly unit
            const double len = std::sqrt(child.rotation[0] * child.rotation[0] + child.rotation[1] * child.rotation[1] +
                                         child.rotation[2] * child.rotation[2] + child.rotation[3] * child.rotation[3]);
            for (double& q : child.rotation) q = len > 0 ? q / len : 0.0;
            if (!(len > 0)) child.rotation = {0, 0, 0, 1};
        }
        child.mesh = mesh;
        child.name = model.nodes[size_t(p.gltfNode)].name + " instance " + std::to_string(p.gltfInstance);
        model.nodes.push_back(std::move(child));
        model.nodes[size_t(p.gltfNode)].children.push_back(int(model.nodes.size() - 1));
    }
    // Instanced nodes now draw through their children; the extension goes where no node uses it.
    for (auto& [node, instances] : instancedNodes) {
        model.nodes[size_t(node)].mesh = -1;
        model.nodes[size_t(node)].extensions.erase("EXT_mesh_gpu_instancing");
    }
    if (!instancedNodes.empty()) {
        bool used = false;
        for (const tinygltf::Node& n : model.nodes) used = used || n.extensions.count("EXT_mesh_gpu_instancing");
        if (!used)
            for (auto* list : {&model.extensionsUsed, &model.extensionsRequired})
                list->erase(std::remove(list->begin(), list->end(), "EXT_mesh_gpu_instancing"), list->end());
    }
    return meshOf;
}

// A COLOR_0 accessor Canopy wrote (it carries extras.canopy).
bool isCanopyColor(const tinygltf::Model& model, int accessor) {
    return accessor >= 0 && size_t(accessor) < model.accessors.size() && model.accessors[size_t(accessor)].extras.IsObject() &&
           model.accessors[size_t(accessor)].extras.Has("canopy");
}

void writeBakedAttributes(tinygltf::Model& model, const scene::Primitive& p, int meshIndex) {
    tinygltf::Primitive& gp = model.meshes[size_t(meshIndex)].primitives[size_t(p.gltfPrimitive)];
    const std::string label = "mesh " + std::to_string(meshIndex) + " primitive " + std::to_string(p.gltfPrimitive);
    auto posIt = gp.attributes.find("POSITION");
    if (posIt == gp.attributes.end()) throw LoadError{label + ": missing POSITION"};
    const AccessorView pos = viewAccessor(model, posIt->second, label + " POSITION");
    const size_t n = pos.count;
    const auto check = [&](size_t size, const char* what) {
        if (size != 0 && size != n)
            throw LoadError{label + ": " + what + " has " + std::to_string(size) + " values but the input primitive has " +
                            std::to_string(n) + " vertices (was the scene loaded from this file?)"};
    };
    check(p.ambientFront.size(), "ambientFront");
    check(p.ambientBack.size(), "ambientBack");
    check(p.visibility.size(), "visibility");
    if (!p.ambientFront.empty()) {
        // The HDR term in _CANOPY_AO; COLOR_0, where viewers show it, gets the term scaled into [0, 1]
        // (colour accessors must stay in range) unless the input primitive has a COLOR_0 of its own.
        // A COLOR_0 next to _CANOPY_AO_BACK without _CANOPY_AO is one an older Canopy wrote.
        const auto color = gp.attributes.find("COLOR_0");
        const bool hasColor = color != gp.attributes.end();
        const bool colorIsOurs =
            hasColor && (isCanopyColor(model, color->second) || (gp.attributes.count("_CANOPY_AO_BACK") && !gp.attributes.count("_CANOPY_AO")));
        gp.attributes["_CANOPY_AO"] = appendFloatAccessor(model, p.ambientFront, TINYGLTF_TYPE_VEC3, "_CANOPY_AO");
        if (!hasColor || colorIsOurs) {
            float scale = 1.f;
            for (const glm::vec3& v : p.ambientFront)
                for (int k = 0; k < 3; ++k)
                    if (std::isfinite(v[k])) scale = std::max(scale, v[k]);
            std::vector<glm::vec3> shown(n);
            for (size_t i = 0; i < n; ++i)
                for (int k = 0; k < 3; ++k)
                    shown[i][k] = std::isfinite(p.ambientFront[i][k]) ? std::clamp(p.ambientFront[i][k] / scale, 0.f, 1.f) : 0.f;
            const int a = appendFloatAccessor(model, shown, TINYGLTF_TYPE_VEC3, "COLOR_0");
            tinygltf::Value::Object record;
            record["scale"] = tinygltf::Value(double(scale));
            record["of"] = tinygltf::Value(std::string("_CANOPY_AO"));
            setExtra(model.accessors[size_t(a)].extras, "canopy", tinygltf::Value(record));
            gp.attributes["COLOR_0"] = a;
        }
    }
    if (!p.ambientBack.empty())
        gp.attributes["_CANOPY_AO_BACK"] = appendFloatAccessor(model, p.ambientBack, TINYGLTF_TYPE_VEC3, "_CANOPY_AO_BACK");
    if (!p.visibility.empty())
        gp.attributes["_CANOPY_VISIBILITY"] = appendFloatAccessor(model, p.visibility, TINYGLTF_TYPE_VEC2, "_CANOPY_VISIBILITY");
}

// ---- writing ----

// A file written beside the output under a temporary name, renamed into place with it; `owned`:
// saveScene made the temporary (not a caller's stageSideFile) and moves it into place itself.
struct SideFile {
    fs::path temp, final;
    bool owned = true;
};

void writeSideFile(const fs::path& final, const unsigned char* data, size_t size, const SaveOptions& options,
                   std::vector<SideFile>& files) {
    std::error_code ec;
    if (!final.parent_path().empty()) fs::create_directories(final.parent_path(), ec);
    const bool owned = !options.stageSideFile;
    const fs::path temp = owned ? fs::path(files::temporaryPathFor(final.string())) : fs::path(options.stageSideFile(final.string()));
    files.push_back({temp, final, owned});
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (out && size) out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    if (out) out.close();
    if (!out) throw LoadError{"could not write " + temp.string()};
}

// The .gltf JSON with buffer 0 written as FINAL_STEM.bin beside it, and the input's external images
// copied beside it (under their relative URIs) unless they already are the same files.
std::string gltfTextAndSideFiles(tinygltf::Model& model, const ImageLoadState& images, const std::vector<int>& external,
                                 const std::string& inputPath, const fs::path& finalPath, const SaveOptions& options,
                                 std::vector<SideFile>& files) {
    const fs::path outDir = finalPath.parent_path(), inDir = fs::path(inputPath).parent_path();
    const std::string binName = finalPath.stem().string() + ".bin";
    std::vector<unsigned char> bin;
    std::swap(bin, model.buffers[0].data);
    const size_t binBytes = bin.size();
    writeSideFile(outDir / binName, bin.data(), bin.size(), options, files);
    for (int i : external) {
        const std::string relative = uriDecode(model.images[size_t(i)].uri);
        const std::vector<unsigned char>& bytes = images.encoded.at(i);
        std::error_code ec;
        if (fs::exists(outDir / relative, ec)) {
            // The input's own file (output beside the input), or an identical copy from an earlier save.
            if (fs::equivalent(outDir / relative, inDir / relative, ec)) continue;
            std::vector<unsigned char> existing;
            std::string ignored;
            if (readRegularFile((outDir / relative).string(), &existing, &ignored) && existing == bytes) continue;
        }
        writeSideFile(outDir / relative, bytes.data(), bytes.size(), options, files);
    }
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(&writeImageCallback, nullptr);
    std::ostringstream text;
    bool ok = false;
    try {
        ok = writer.WriteGltfSceneToStream(&model, text, /*prettyPrint*/ true, /*writeBinary*/ false);
    } catch (...) {
        ok = false;
    }
    std::swap(bin, model.buffers[0].data);
    if (!ok) throw LoadError{"could not serialise the glTF JSON"};
    json doc = json::parse(text.str(), nullptr, false);
    if (doc.is_discarded() || !doc.contains("buffers") || !doc["buffers"].is_array() || doc["buffers"].empty())
        throw LoadError{"could not serialise the glTF JSON"};
    doc["buffers"][0]["uri"] = uriEncode(binName);
    doc["buffers"][0]["byteLength"] = binBytes;
    return doc.dump(2) + "\n";
}

// The temporaries saveScene made (a caller removes its own staged ones).
void removeSideFiles(const std::vector<SideFile>& files) {
    std::error_code ec;
    for (const SideFile& f : files)
        if (f.owned) fs::remove(f.temp, ec);
}

void saveInto(const std::string& inputPath, const scene::Scene& s, const std::string& outputPath, const SaveOptions& options) {
    const std::string ext = lowerExtension(outputPath);
    if (ext != ".glb" && ext != ".gltf") throw LoadError{"output must end in .glb or .gltf"};
    tinygltf::Model model;
    ImageLoadState images;
    images.decode = false;  // keep the original encoded bytes: no re-encoding, no quality loss
    std::string problem;
    std::vector<unsigned char> bytes;
    if (!readRegularFile(inputPath, &bytes, &problem) || !parseModel(bytes, inputPath, &images, &model, nullptr, &problem))
        throw LoadError{problem};

    recordClassification(model, s);
    const std::map<InstanceKey, int> meshOf = assignMeshes(model, s);
    std::map<std::pair<int, int>, bool> done;  // (mesh written, primitive): first instance wins
    for (const scene::Primitive& p : s.primitives) {
        if (!hasBake(p)) continue;
        const int meshIndex = meshOf.at({p.gltfMesh, p.gltfNode, p.gltfInstance});
        if (done[{meshIndex, p.gltfPrimitive}]) continue;
        done[{meshIndex, p.gltfPrimitive}] = true;
        writeBakedAttributes(model, p, meshIndex);
    }
    ensurePositionBounds(model, inputPath);
    recordFile(model, options);
    const bool binary = ext == ".glb";
    std::vector<int> externalImages;
    consolidateBuffers(model, images, /*keepExternalImages*/ !binary, &externalImages);

    const fs::path out(outputPath);
    std::error_code ec;
    if (fs::is_directory(out, ec)) throw LoadError{"output is a directory"};
    std::vector<SideFile> sideFiles;
    std::string text;
    if (!binary) {
        try {
            text = gltfTextAndSideFiles(model, images, externalImages, inputPath, options.finalPath.empty() ? out : fs::path(options.finalPath),
                                        options, sideFiles);
        } catch (...) {
            removeSideFiles(sideFiles);
            throw;
        }
    }
    const std::string temp = files::temporaryPathFor(out.string());
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(&writeImageCallback, nullptr);
    bool ok = false;
    try {
        if (binary) {
            ok = writer.WriteGltfSceneToFile(&model, temp, /*embedImages*/ true, /*embedBuffers*/ true, /*prettyPrint*/ false, binary);
        } else {
            std::ofstream f(temp, std::ios::binary | std::ios::trunc);
            f.write(text.data(), std::streamsize(text.size()));
            f.close();
            ok = bool(f);
        }
    } catch (...) {
        ok = false;
    }
    if (!ok) {
        fs::remove(temp, ec);
        removeSideFiles(sideFiles);
        throw LoadError{"could not write " + temp};
    }
    // The side files (.bin, images) first, the .gltf that names them last: a reader never finds a
    // .gltf whose buffers are not there yet.
    // saveScene puts the output path before the problem; moveIntoPlace's messages start with the path moved.
    const auto withoutOutputPath = [&](const std::string& m) {
        return m.rfind(outputPath + ": ", 0) == 0 ? m.substr(outputPath.size() + 2) : m;
    };
    for (const SideFile& f : sideFiles) {
        if (!f.owned) continue;  // the caller's, moved with its other outputs
        if (!files::moveIntoPlace(f.temp.string(), f.final.string(), &problem)) {
            fs::remove(temp, ec);
            removeSideFiles(sideFiles);
            throw LoadError{problem};
        }
    }
    if (!files::moveIntoPlace(temp, out.string(), &problem)) throw LoadError{withoutOutputPath(problem)};
}

}  // namespace

Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, std::string* error) {
    return saveScene(inputPath, scene, outputPath, SaveOptions{}, error);
}

Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, const SaveOptions& options,
                 std::string* error) {
    return guardedCall(outputPath, "saving", " (input " + inputPath + ")", error,
                       [&] { saveInto(inputPath, scene, outputPath, options); });
}

}  // namespace canopy::gltf
