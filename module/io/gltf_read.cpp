// glTF files read and checked before anything is loaded from them (canopy::gltf internals): the
// file itself (regular files only, size limits), the GLB container, the JSON checks of
// gltf_check.cpp, tinygltf's parse, and accessors bounds-checked before a byte is read (tinygltf
// does not). tinygltf is Debian's compiled library: no TINYGLTF_IMPLEMENTATION here.
#include "gltf_internal.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace canopy::gltf::detail {

namespace fs = std::filesystem;

namespace {

// tinygltf's file callbacks, restricted to regular files (external buffers and images).
bool fsFileExists(const std::string& path, void*) {
    std::error_code ec;
    return fs::is_regular_file(path, ec);
}
std::string fsExpandFilePath(const std::string& path, void*) { return path; }  // no ~ or $VAR expansion
bool fsReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
    std::string problem;
    if (readRegularFile(path, out, &problem)) return true;
    if (err) *err += path + ": " + problem + "\n";
    return false;
}
bool fsWriteWholeFile(std::string* err, const std::string& path, const std::vector<unsigned char>& contents, void*) {
    std::ofstream f(path, std::ios::binary);
    if (f) f.write(reinterpret_cast<const char*>(contents.data()), std::streamsize(contents.size()));
    if (!f && err) *err += "cannot write " + path + "\n";
    return bool(f);
}

// Deepest [ / { nesting of JSON text (strings skipped), stopping once past `limit`.
size_t jsonNesting(const unsigned char* text, size_t size, size_t limit) {
    size_t depth = 0, deepest = 0;
    bool inString = false;
    for (size_t i = 0; i < size && deepest <= limit; ++i) {
        const unsigned char c = text[i];
        if (inString) {
            if (c == '\\') ++i;
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return deepest;
}

uint32_t readU32(const unsigned char* p) {
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}

bool isGlb(const std::vector<unsigned char>& bytes) { return bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0; }

// The GLB container checked before tinygltf sees it: header, and each chunk inside the file.
bool checkGlbContainer(const std::vector<unsigned char>& bytes, std::string* problem) {
    const size_t size = bytes.size();
    if (size < 20) {
        *problem = "truncated GLB: " + std::to_string(size) + " bytes, smaller than the 12-byte header and a chunk header";
        return false;
    }
    const uint32_t version = readU32(&bytes[4]), length = readU32(&bytes[8]);
    if (version != 2) {
        *problem = "GLB version " + std::to_string(version) + " is not supported (only 2)";
        return false;
    }
    if (length > size) {
        *problem = "truncated GLB: header says " + std::to_string(length) + " bytes, file has " + std::to_string(size);
        return false;
    }
    const uint32_t jsonLength = readU32(&bytes[12]);
    if (std::memcmp(&bytes[16], "JSON", 4) != 0) {
        *problem = "GLB: first chunk is not JSON";
        return false;
    }
    if (uint64_t(20) + jsonLength > length) {
        *problem = "GLB: JSON chunk of " + std::to_string(jsonLength) + " bytes runs past the end of the file (" +
                   std::to_string(length) + " bytes)";
        return false;
    }
    const uint64_t binStart = 20ull + jsonLength;
    if (binStart + 8 <= length) {
        const uint32_t binLength = readU32(&bytes[binStart]);
        if (binStart + 8 + binLength > length) {
            *problem = "GLB: BIN chunk of " + std::to_string(binLength) + " bytes runs past the end of the file (" +
                       std::to_string(length) + " bytes)";
            return false;
        }
    } else if (binStart != length && binStart + 8 > length) {
        *problem = "truncated GLB: incomplete chunk header after the JSON chunk";
        return false;
    }
    return true;
}

// Dimensions declared by a PNG (IHDR) or baseline/progressive JPEG (SOFn) header, read before any
// decoder runs: a few bytes can declare a 60000 x 60000 image that stb would allocate and fill.
// Returns false for anything else (glTF 2.0 core textures are PNG or JPEG only).
bool declaredImageSize(const unsigned char* b, size_t n, uint64_t* width, uint64_t* height) {
    const auto be32 = [&](size_t at) { return (uint32_t(b[at]) << 24) | (uint32_t(b[at + 1]) << 16) | (uint32_t(b[at + 2]) << 8) | b[at + 3]; };
    if (n >= 24 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(b + 12, "IHDR", 4) == 0) {
        *width = be32(16);
        *height = be32(20);
        return true;
    }
    if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
        size_t at = 2;
        while (at + 9 < n) {
            if (b[at] != 0xFF) return false;
            const unsigned char marker = b[at + 1];
            if (marker == 0xFF) {  // fill byte
                ++at;
                continue;
            }
            const size_t length = (size_t(b[at + 2]) << 8) | b[at + 3];
            if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
                *height = (uint32_t(b[at + 5]) << 8) | b[at + 6];
                *width = (uint32_t(b[at + 7]) << 8) | b[at + 8];
                return true;
            }
            if (length < 2) return false;
            at += 2 + length;
        }
    }
    return false;
}

constexpr uint64_t kMaxTexturePixels = uint64_t(1) << 24;  // 4096 x 4096, the largest alpha mask Canopy takes
constexpr uint64_t kMaxTextureSide = 16384;

bool loadImageCallback(tinygltf::Image* image, const int imageIndex, std::string* /*err*/, std::string* warn, int reqWidth,
                       int reqHeight, const unsigned char* bytes, int size, void* user) {
    auto* state = static_cast<ImageLoadState*>(user);
    if (!state->decode) {
        if (bytes && size > 0) state->encoded[imageIndex].assign(bytes, bytes + size);
        return true;
    }
    uint64_t declaredWidth = 0, declaredHeight = 0;
    const bool known = bytes && size > 0 && declaredImageSize(bytes, size_t(size), &declaredWidth, &declaredHeight);
    if (!known || declaredWidth == 0 || declaredHeight == 0 || declaredWidth > kMaxTextureSide || declaredHeight > kMaxTextureSide ||
        declaredWidth * declaredHeight > kMaxTexturePixels) {
        const std::string label = image->uri.empty() ? ("image " + std::to_string(imageIndex)) : image->uri;
        if (state->warnings)
            state->warnings->push_back("texture '" + label + "' " +
                                       (known ? "declares " + std::to_string(declaredWidth) + "x" + std::to_string(declaredHeight) +
                                                    " pixels (limit 4096x4096 = 2^24); it is ignored"
                                              : std::string("is not a PNG or JPEG image; it is ignored")));
        state->undecodable.push_back(imageIndex);
        image->image.clear();
        image->width = image->height = 0;
        return true;
    }
    std::string decodeError;
    if (!tinygltf::LoadImageData(image, imageIndex, &decodeError, warn, reqWidth, reqHeight, bytes, size, nullptr)) {
        const std::string label = image->uri.empty() ? ("image " + std::to_string(imageIndex)) : image->uri;
        if (state->warnings) state->warnings->push_back("texture '" + label + "' could not be decoded; it is ignored");
        state->undecodable.push_back(imageIndex);
        image->image.clear();
        image->width = image->height = 0;
    }
    return true;
}

// The checks on the raw JSON (gltf_check.cpp) before tinygltf sees it: every index in range,
// required extensions read. `document` keeps the parsed JSON (extras are read from it); one
// warning line names whatever the loader ignores.
bool checkDocument(const unsigned char* text, size_t size, json* document, std::vector<std::string>* warnings, std::string* problem) {
    *document = json::parse(text, text + size, nullptr, /*allow_exceptions*/ false);
    if (document->is_discarded()) {
        *document = json();
        return true;  // tinygltf names the syntax error
    }
    if (const std::string p = detail::checkIndices(*document); !p.empty()) {
        *problem = p;
        return false;
    }
    if (const std::string e = detail::unsupportedRequiredExtension(*document); !e.empty()) {
        *problem = "extensionsRequired names " + e + ", which Canopy does not read (docs/assets.md lists what it reads)";
        return false;
    }
    if (warnings)
        if (const std::string line = detail::unsupportedFeatures(*document); !line.empty())
            warnings->push_back("not supported, ignored: " + line);
    return true;
}

int componentCount(int type) {
    switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;  // matrices are no vertex attributes we read
    }
}

int componentBytes(int componentType) {
    switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

}  // namespace

// Reads a regular file only: a FIFO, a device or /proc file would block or never end.
bool readRegularFile(const std::string& path, std::vector<unsigned char>* bytes, std::string* problem) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) {
        *problem = "file not found";
        return false;
    }
    if (fs::is_directory(st)) {
        *problem = "is a directory, not a glTF file";
        return false;
    }
    if (!fs::is_regular_file(st)) {
        *problem = "is not a regular file (device, FIFO or socket)";
        return false;
    }
    const uintmax_t size = fs::file_size(path, ec);
    if (ec) {
        *problem = "cannot read the file size: " + ec.message();
        return false;
    }
    if (size > kMaxFileBytes) {
        *problem = "file of " + std::to_string(size) + " bytes exceeds the 2 GiB limit";
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        *problem = "cannot open the file for reading";
        return false;
    }
    bytes->resize(size_t(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes->data()), std::streamsize(size))) {
        *problem = "read error";
        return false;
    }
    if (bytes->empty()) {
        *problem = "file is empty";
        return false;
    }
    return true;
}

// Writing: images are all moved into buffer views before writing, nothing to encode.
bool writeImageCallback(const std::string*, const std::string*, const tinygltf::Image*, bool, std::string*, void*) { return false; }

// Parses `bytes` (the contents of `path`) into `model`. Fails with a message for invalid files.
bool parseModel(const std::vector<unsigned char>& bytes, const std::string& path, ImageLoadState* images, tinygltf::Model* model,
                std::vector<std::string>* warnings, std::string* problem, json* documentOut) {
    json localDocument;
    json& document = documentOut ? *documentOut : localDocument;
    if (bytes.empty()) {
        *problem = "file is empty";
        return false;
    }
    if (bytes.size() > kMaxFileBytes) {
        *problem = "input of " + std::to_string(bytes.size()) + " bytes exceeds the 2 GiB limit";
        return false;
    }
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&loadImageCallback, images);
    loader.SetStoreOriginalJSONForExtrasAndExtensions(false);
    tinygltf::FsCallbacks fsCallbacks{&fsFileExists, &fsExpandFilePath, &fsReadWholeFile, &fsWriteWholeFile, nullptr};
    loader.SetFsCallbacks(fsCallbacks);
    std::string err, warn;
    std::string baseDir = fs::path(path).parent_path().string();
    if (baseDir.empty()) baseDir = ".";
    bool ok;
    if (isGlb(bytes)) {
        if (!checkGlbContainer(bytes, problem)) return false;
        const uint32_t jsonLength = readU32(&bytes[12]);
        if (jsonNesting(&bytes[20], jsonLength, kMaxJsonNesting) > kMaxJsonNesting) {
            *problem = "invalid glTF: JSON nested deeper than " + std::to_string(kMaxJsonNesting) + " levels";
            return false;
        }
        if (!checkDocument(&bytes[20], jsonLength, &document, warnings, problem)) return false;
        ok = loader.LoadBinaryFromMemory(model, &err, &warn, bytes.data(), unsigned(bytes.size()), baseDir);
    } else {
        // Text glTF must at least start like a JSON object (skip a UTF-8 BOM and whitespace).
        size_t i = 0;
        if (bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF) i = 3;
        while (i < bytes.size() && std::isspace(bytes[i])) ++i;
        if (i >= bytes.size() || bytes[i] != '{') {
            *problem = "not a glTF file (neither GLB magic nor a JSON object)";
            return false;
        }
        if (jsonNesting(bytes.data(), bytes.size(), kMaxJsonNesting) > kMaxJsonNesting) {
            *problem = "invalid glTF: JSON nested deeper than " + std::to_string(kMaxJsonNesting) + " levels";
            return false;
        }
        if (!checkDocument(bytes.data(), bytes.size(), &document, warnings, problem)) return false;
        ok = loader.LoadASCIIFromString(model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), unsigned(bytes.size()),
                                        baseDir);
    }
    if (!warn.empty() && warnings) {
        // tinygltf's warnings are one per line. Its two lines about a missing external image are left
        // out: the loader names that texture itself ("texture '...' is missing").
        size_t start = 0;
        while (start < warn.size()) {
            size_t end = warn.find('\n', start);
            if (end == std::string::npos) end = warn.size();
            const std::string line = warn.substr(start, end - start);
            const bool missingImage = line.rfind("File not found : ", 0) == 0 || line.rfind("Failed to load external 'uri' for image", 0) == 0;
            if (!line.empty() && !missingImage) warnings->push_back(line);
            start = end + 1;
        }
    }
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        *problem = "invalid glTF: " + (err.empty() ? std::string("tinygltf could not parse it") : err);
        return false;
    }
    return true;
}

double AccessorView::component(size_t element, int c) const {
    if (!base) return 0.0;
    const unsigned char* p = base + element * stride + size_t(c) * size_t(componentBytes(componentType));
    switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v;
        std::memcpy(&v, p, 1);
        return normalized ? std::max(double(v) / 127.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? double(*p) / 255.0 : double(*p);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(double(v) / 32767.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? double(v) / 65535.0 : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        std::memcpy(&v, p, 4);
        return double(v);
    }
    }
    return 0.0;
}

uint32_t AccessorView::integer(size_t element) const {
    if (!base) return 0;
    const unsigned char* p = base + element * stride;
    switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        std::memcpy(&v, p, 4);
        return std::isfinite(v) && v >= 0.f && v < 4294967296.f ? uint32_t(v) : 0u;
    }
    }
    return 0;
}

// Checks accessor `index` lies inside its bufferView and buffer; `what` names it in messages.
AccessorView viewAccessor(const tinygltf::Model& model, int index, const std::string& what) {
    if (index < 0 || size_t(index) >= model.accessors.size())
        throw LoadError{what + ": accessor " + std::to_string(index) + " does not exist (" + std::to_string(model.accessors.size()) +
                        " accessors)"};
    const tinygltf::Accessor& a = model.accessors[size_t(index)];
    const std::string name = what + " (accessor " + std::to_string(index) + ")";
    AccessorView view;
    view.components = componentCount(a.type);
    view.componentType = a.componentType;
    view.normalized = a.normalized;
    view.count = a.count;
    const int cbytes = componentBytes(a.componentType);
    if (view.components == 0) throw LoadError{name + ": unsupported accessor type " + std::to_string(a.type)};
    if (cbytes == 0) throw LoadError{name + ": unsupported component type " + std::to_string(a.componentType)};
    if (a.sparse.isSparse) throw LoadError{name + ": sparse accessors are not supported"};
    // Without a bufferView an accessor is all zeros of any declared count: bound it before anything is sized by it.
    if (a.count > kMaxAccessorElements)
        throw LoadError{name + ": count " + std::to_string(a.count) + " exceeds the limit of " + std::to_string(kMaxAccessorElements) +
                        " elements"};
    if (a.bufferView < 0) return view;  // zeros
    if (size_t(a.bufferView) >= model.bufferViews.size())
        throw LoadError{name + ": bufferView " + std::to_string(a.bufferView) + " does not exist"};
    const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
        throw LoadError{name + ": bufferView " + std::to_string(a.bufferView) + " names buffer " + std::to_string(bv.buffer) +
                        " which does not exist"};
    const tinygltf::Buffer& buffer = model.buffers[size_t(bv.buffer)];
    if (bv.byteOffset > buffer.data.size() || bv.byteLength > buffer.data.size() - bv.byteOffset)
        throw LoadError{name + ": bufferView " + std::to_string(a.bufferView) + " (offset " + std::to_string(bv.byteOffset) +
                        ", length " + std::to_string(bv.byteLength) + ") lies outside buffer " + std::to_string(bv.buffer) + " (" +
                        std::to_string(buffer.data.size()) + " bytes)"};
    const size_t elementBytes = size_t(cbytes) * size_t(view.components);
    view.stride = bv.byteStride ? bv.byteStride : elementBytes;
    if (view.stride < elementBytes)
        throw LoadError{name + ": byteStride " + std::to_string(bv.byteStride) + " is smaller than one element (" +
                        std::to_string(elementBytes) + " bytes)"};
    if (a.count > 0) {
        // last byte read = byteOffset + stride * (count - 1) + elementBytes, computed without overflow
        const double needed = double(a.byteOffset) + double(view.stride) * double(a.count - 1) + double(elementBytes);
        if (needed > double(bv.byteLength))
            throw LoadError{name + ": " + std::to_string(a.count) + " elements at offset " + std::to_string(a.byteOffset) +
                            " run past the end of bufferView " + std::to_string(a.bufferView) + " (" +
                            std::to_string(bv.byteLength) + " bytes)"};
    }
    view.base = buffer.data.data() + bv.byteOffset + a.byteOffset;
    return view;
}

glm::dmat4 trsMatrix(const glm::dvec3& translation, const glm::dvec4& rotationXyzw, const glm::dvec3& scale) {
    glm::dmat4 r(1.0);
    // glTF stores (x, y, z, w); glm's constructor takes (w, x, y, z).
    const glm::dquat q(rotationXyzw.w, rotationXyzw.x, rotationXyzw.y, rotationXyzw.z);
    const double len = glm::length(q);
    if (len > 0.0 && std::isfinite(len)) r = glm::mat4_cast(q / len);
    return glm::translate(glm::dmat4(1.0), translation) * r * glm::scale(glm::dmat4(1.0), scale);
}

glm::dmat4 localMatrix(const tinygltf::Node& node) {
    if (node.matrix.size() == 16) {
        glm::dmat4 m;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[size_t(c * 4 + r)];
        return m;
    }
    const std::vector<double>&t = node.translation, &r = node.rotation, &s = node.scale;
    return trsMatrix(t.size() == 3 ? glm::dvec3(t[0], t[1], t[2]) : glm::dvec3(0.0),
                     r.size() == 4 ? glm::dvec4(r[0], r[1], r[2], r[3]) : glm::dvec4(0.0, 0.0, 0.0, 1.0),
                     s.size() == 3 ? glm::dvec3(s[0], s[1], s[2]) : glm::dvec3(1.0));
}

GpuInstanceAccessors gpuInstanceAccessors(const tinygltf::Model& model, int node) {
    GpuInstanceAccessors out;
    const tinygltf::Node& n = model.nodes[size_t(node)];
    const auto it = n.extensions.find("EXT_mesh_gpu_instancing");
    if (it == n.extensions.end() || !it->second.IsObject() || !it->second.Has("attributes")) return out;
    const tinygltf::Value& attributes = it->second.Get("attributes");
    out.path = "nodes[" + std::to_string(node) + "].extensions.EXT_mesh_gpu_instancing.attributes.";
    bool any = false;
    const char* names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
    for (int k = 0; k < 3; ++k) {
        if (!attributes.Has(names[k]) || !attributes.Get(names[k]).IsNumber()) continue;
        const std::string at = out.path + names[k];
        out.views[k] = viewAccessor(model, int(attributes.Get(names[k]).GetNumberAsDouble()), at);
        if (out.views[k].components != (k == 1 ? 4 : 3)) throw LoadError{at + ": must be " + (k == 1 ? "VEC4" : "VEC3")};
        if (any && out.views[k].count != out.count)
            throw LoadError{at + ": " + std::to_string(out.views[k].count) + " instances, the other attributes have " +
                            std::to_string(out.count)};
        out.count = out.views[k].count;
        any = true;
    }
    if (out.count > kMaxInstances)
        throw LoadError{out.path.substr(0, out.path.size() - 12) + ": " + std::to_string(out.count) + " instances exceed the limit of " +
                        std::to_string(kMaxInstances)};
    return out;
}

void GpuInstanceAccessors::trs(size_t i, glm::dvec3* t, glm::dvec4* r, glm::dvec3* s) const {
    *t = views[0].count ? glm::dvec3(views[0].component(i, 0), views[0].component(i, 1), views[0].component(i, 2)) : glm::dvec3(0.0);
    *r = views[1].count ? glm::dvec4(views[1].component(i, 0), views[1].component(i, 1), views[1].component(i, 2), views[1].component(i, 3))
                        : glm::dvec4(0.0, 0.0, 0.0, 1.0);
    *s = views[2].count ? glm::dvec3(views[2].component(i, 0), views[2].component(i, 1), views[2].component(i, 2)) : glm::dvec3(1.0);
}

// A node's EXT_mesh_gpu_instancing instances as TRS-only nodes (empty without the extension).
std::vector<tinygltf::Node> gpuInstances(const tinygltf::Model& model, int node) {
    const GpuInstanceAccessors accessors = gpuInstanceAccessors(model, node);
    std::vector<tinygltf::Node> out(accessors.count);
    for (size_t i = 0; i < accessors.count; ++i) {
        glm::dvec3 t, s;
        glm::dvec4 r;
        accessors.trs(i, &t, &r, &s);
        tinygltf::Node& trs = out[i];
        if (accessors.views[0].count) trs.translation = {t.x, t.y, t.z};
        if (accessors.views[1].count) trs.rotation = {r.x, r.y, r.z, r.w};
        if (accessors.views[2].count) trs.scale = {s.x, s.y, s.z};
    }
    return out;
}

}  // namespace canopy::gltf::detail
