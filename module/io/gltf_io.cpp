// glTF 2.0 import/export for the CPU scene model, on top of tinygltf (Debian's compiled library:
// no TINYGLTF_IMPLEMENTATION here). tinygltf parses the JSON and resolves buffers and images; every
// accessor is bounds-checked here before a byte is read, because tinygltf does not.
#include <canopy/atomic_file.h>
#include <canopy/gltf.h>

#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

namespace canopy::gltf {

using scene::AlphaMode;
using scene::SurfaceClass;

namespace {

namespace fs = std::filesystem;

// A failure carrying the message that follows "<path>: ".
struct LoadError {
    std::string message;
};

// ---------------------------------------------------------------------------------------------
// Reading the file
// ---------------------------------------------------------------------------------------------

// Limits on hostile input: far beyond any real tree asset, small enough that a tiny file cannot make
// the loader allocate gigabytes or run for minutes.
constexpr uint64_t kMaxFileBytes = uint64_t(1) << 31;      // tinygltf takes the size as unsigned int
constexpr size_t kMaxAccessorElements = size_t(1) << 26;  // per accessor (67M vertices or indices)
constexpr size_t kMaxSceneVertices = size_t(1) << 27;     // flattened over all node instances
constexpr size_t kMaxInstances = size_t(1) << 16;          // mesh instances after expanding the node graph
constexpr size_t kMaxNodeDepth = 1024;                     // node hierarchy depth (the walk recurses)
constexpr size_t kMaxJsonNesting = 512;                    // tinygltf parses extras/extensions recursively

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

// Image callbacks: decode through tinygltf's stb loader, but a failure is a warning, not a failed load.
struct ImageLoadState {
    bool decode = true;                                 // false: keep the encoded bytes (for saving)
    std::vector<std::string>* warnings = nullptr;
    std::map<int, std::vector<unsigned char>> encoded;  // image index -> original bytes (decode == false)
    std::vector<int> undecodable;                       // images already reported
};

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

// Writing: images are all moved into buffer views before writing, nothing to encode.
bool writeImageCallback(const std::string*, const std::string*, const tinygltf::Image*, bool, std::string*, void*) { return false; }

// Parses `bytes` (the contents of `path`) into `model`. Fails with a message for invalid files.
bool parseModel(const std::vector<unsigned char>& bytes, const std::string& path, ImageLoadState* images, tinygltf::Model* model,
                std::vector<std::string>* warnings, std::string* problem) {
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
        ok = loader.LoadASCIIFromString(model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), unsigned(bytes.size()),
                                        baseDir);
    }
    if (!warn.empty() && warnings) {
        // tinygltf's warnings are one per line.
        size_t start = 0;
        while (start < warn.size()) {
            size_t end = warn.find('\n', start);
            if (end == std::string::npos) end = warn.size();
            if (end > start) warnings->push_back(warn.substr(start, end - start));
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

// ---------------------------------------------------------------------------------------------
// Accessors, validated
// ---------------------------------------------------------------------------------------------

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

struct AccessorView {
    const unsigned char* base = nullptr;  // null: no bufferView, all zeros (glTF allows this)
    size_t stride = 0, count = 0;
    int componentType = 0, components = 0;
    bool normalized = false;

    double component(size_t element, int c) const {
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
    uint32_t integer(size_t element) const {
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
};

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

glm::dmat4 localMatrix(const tinygltf::Node& node) {
    if (node.matrix.size() == 16) {
        glm::dmat4 m;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[size_t(c * 4 + r)];
        return m;
    }
    glm::dmat4 t(1.0), r(1.0), s(1.0);
    if (node.translation.size() == 3) t = glm::translate(glm::dmat4(1.0), glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
    if (node.rotation.size() == 4) {
        // glTF stores (x, y, z, w); glm's constructor takes (w, x, y, z).
        glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
        const double len = glm::length(q);
        if (len > 0.0 && std::isfinite(len)) r = glm::mat4_cast(q / len);
    }
    if (node.scale.size() == 3) s = glm::scale(glm::dmat4(1.0), glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
    return t * r * s;
}

struct Instance {
    int node;
    glm::dmat4 world;
};

void collectInstances(const tinygltf::Model& model, int node, const glm::dmat4& parent, std::vector<char>& onPath,
                      std::vector<Instance>& out, size_t depth) {
    if (node < 0 || size_t(node) >= model.nodes.size()) throw LoadError{"node " + std::to_string(node) + " does not exist"};
    if (depth > kMaxNodeDepth) throw LoadError{"node hierarchy deeper than " + std::to_string(kMaxNodeDepth) + " levels"};
    if (onPath[size_t(node)]) throw LoadError{"node " + std::to_string(node) + " is its own ancestor (cycle in the node hierarchy)"};
    onPath[size_t(node)] = 1;
    const tinygltf::Node& n = model.nodes[size_t(node)];
    const glm::dmat4 world = parent * localMatrix(n);
    for (int k = 0; k < 16; ++k)
        if (!std::isfinite(world[k / 4][k % 4])) throw LoadError{"node " + std::to_string(node) + " has a non-finite transform"};
    if (n.mesh >= 0) out.push_back({node, world});
    // A node may be shared by many parents (a DAG): the expansion can grow exponentially in the file size.
    if (out.size() > kMaxInstances)
        throw LoadError{"the node graph expands to more than " + std::to_string(kMaxInstances) + " mesh instances"};
    for (int child : n.children) collectInstances(model, child, world, onPath, out, depth + 1);
    onPath[size_t(node)] = 0;
}

std::vector<Instance> sceneInstances(const tinygltf::Model& model) {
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
    std::vector<Instance> out;
    std::vector<char> onPath(model.nodes.size(), 0);
    for (int r : roots) collectInstances(model, r, glm::dmat4(1.0), onPath, out, 0);
    return out;
}

// ---------------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------------

void loadMaterials(const tinygltf::Model& model, const LoadOptions& options, const std::vector<int>& imageToTexture, scene::Scene& s) {
    for (size_t mi = 0; mi < model.materials.size(); ++mi) {
        const tinygltf::Material& gm = model.materials[mi];
        scene::Material m;
        m.name = gm.name;
        m.baseColor = factor4(gm.pbrMetallicRoughness.baseColorFactor, glm::vec4(1.f));
        int gltfTexture = gm.pbrMetallicRoughness.baseColorTexture.index;
        if (auto it = gm.extensions.find("KHR_materials_pbrSpecularGlossiness"); it != gm.extensions.end() && it->second.IsObject()) {
            const tinygltf::Value& sg = it->second;
            if (sg.Has("diffuseFactor")) m.baseColor = valueVec4(sg.Get("diffuseFactor"), m.baseColor);
            if (sg.Has("diffuseTexture")) gltfTexture = textureIndexOf(sg.Get("diffuseTexture"));
        }
        if (gm.alphaMode == "MASK")
            m.alphaMode = AlphaMode::Mask;
        else if (gm.alphaMode == "BLEND")
            m.alphaMode = AlphaMode::Blend;
        m.alphaCutoff = std::isfinite(gm.alphaCutoff) ? float(std::clamp(gm.alphaCutoff, 0.0, 1.0)) : 0.5f;
        m.doubleSided = gm.doubleSided;
        m.transparency = std::clamp(std::isfinite(options.defaultLeafTransparency) ? options.defaultLeafTransparency : 0.3f, 0.f, 1.f);
        if (auto it = gm.extensions.find("KHR_materials_diffuse_transmission"); it != gm.extensions.end()) {
            m.hasTransmission = true;
            double f = 0.0;  // the extension's default
            if (it->second.IsObject() && it->second.Has("diffuseTransmissionFactor") &&
                it->second.Get("diffuseTransmissionFactor").IsNumber())
                f = it->second.Get("diffuseTransmissionFactor").GetNumberAsDouble();
            m.transparency = std::isfinite(f) ? float(std::clamp(f, 0.0, 1.0)) : 0.f;
        }
        if (gltfTexture >= 0) {
            const int image = size_t(gltfTexture) < model.textures.size() ? model.textures[size_t(gltfTexture)].source : -1;
            if (image >= 0 && size_t(image) < imageToTexture.size()) m.baseColorTexture = imageToTexture[size_t(image)];
            if (m.baseColorTexture < 0 && options.loadTextures)
                s.warnings.push_back("material '" + gm.name + "': base colour texture " + std::to_string(gltfTexture) +
                                     " is unavailable; the material is untextured");
        }
        s.materials.push_back(m);
    }
}

SurfaceClass classifyPrimitive(const LoadOptions& options, const std::string& materialName, const std::string& meshName) {
    for (const auto& [name, surface] : options.overrides)
        if (name == meshName || (!materialName.empty() && name == materialName)) return surface;
    return scene::classify(materialName, meshName, options.rules);
}

void readVec3s(const AccessorView& v, std::vector<glm::vec3>& out) {
    out.resize(v.count);
    for (size_t i = 0; i < v.count; ++i) {
        const float x = float(v.component(i, 0));
        out[i] = v.components >= 3 ? glm::vec3(x, float(v.component(i, 1)), float(v.component(i, 2))) : glm::vec3(x);
    }
}

void loadPrimitive(const tinygltf::Model& model, const Instance& inst, int meshIndex, int primIndex, const LoadOptions& options,
                   int defaultMaterial, scene::Scene& s, bool* hadLeafIds, size_t* flattened) {
    const tinygltf::Mesh& mesh = model.meshes[size_t(meshIndex)];
    const tinygltf::Primitive& gp = mesh.primitives[size_t(primIndex)];
    const std::string meshName = mesh.name.empty() ? model.nodes[size_t(inst.node)].name : mesh.name;
    const std::string label = "mesh '" + meshName + "' primitive " + std::to_string(primIndex);
    if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != -1) {
        s.warnings.push_back(label + ": mode " + std::to_string(gp.mode) + " is not TRIANGLES; skipped");
        return;
    }
    const auto attribute = [&](const char* name) -> int {
        auto it = gp.attributes.find(name);
        return it == gp.attributes.end() ? -1 : it->second;
    };
    const int positionAccessor = attribute("POSITION");
    if (positionAccessor < 0) throw LoadError{label + ": missing POSITION attribute"};
    const AccessorView pos = viewAccessor(model, positionAccessor, label + " POSITION");
    if (pos.components != 3) throw LoadError{label + ": POSITION is not VEC3"};
    const size_t vertexCount = pos.count;
    if (vertexCount >= (size_t(1) << 32)) throw LoadError{label + ": too many vertices"};
    // Indices are counted once their accessor is checked (below); the positions count now.
    *flattened += vertexCount;
    if (*flattened > kMaxSceneVertices)
        throw LoadError{label + ": the flattened scene exceeds " + std::to_string(kMaxSceneVertices) +
                        " vertices and indices (too many node instances of large meshes)"};
    const auto sameCount = [&](const AccessorView& v, const char* name) {
        if (v.count != vertexCount)
            throw LoadError{label + ": " + name + " has " + std::to_string(v.count) + " elements but POSITION has " + std::to_string(vertexCount)};
    };

    scene::Primitive p;
    p.name = meshName + " / " + std::to_string(primIndex);
    p.gltfMesh = meshIndex;
    p.gltfPrimitive = primIndex;
    p.gltfNode = inst.node;
    const std::string materialName =
        gp.material >= 0 && size_t(gp.material) < model.materials.size() ? model.materials[size_t(gp.material)].name : std::string();
    p.material = gp.material >= 0 && size_t(gp.material) < model.materials.size() ? gp.material : defaultMaterial;
    p.surface = classifyPrimitive(options, materialName, meshName);

    const glm::dmat4& world = inst.world;
    const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(world)));
    p.positions.resize(vertexCount);
    for (size_t i = 0; i < vertexCount; ++i) {
        const glm::dvec3 local(pos.component(i, 0), pos.component(i, 1), pos.component(i, 2));
        if (!std::isfinite(local.x) || !std::isfinite(local.y) || !std::isfinite(local.z))
            throw LoadError{label + ": vertex " + std::to_string(i) + " has a non-finite (NaN/Inf) position"};
        const glm::dvec4 w = world * glm::dvec4(local, 1.0);
        p.positions[i] = glm::vec3(w);
        if (!std::isfinite(p.positions[i].x) || !std::isfinite(p.positions[i].y) || !std::isfinite(p.positions[i].z))
            throw LoadError{label + ": vertex " + std::to_string(i) + " is non-finite after the node transform"};
    }
    if (int a = attribute("NORMAL"); a >= 0) {
        const AccessorView v = viewAccessor(model, a, label + " NORMAL");
        sameCount(v, "NORMAL");
        p.normals.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) {
            const glm::dvec3 n = normalMatrix * glm::dvec3(v.component(i, 0), v.component(i, 1), v.component(i, 2));
            const double len = glm::length(n);
            p.normals[i] = len > 1e-20 && std::isfinite(len) ? glm::vec3(n / len) : glm::vec3(0.f, 1.f, 0.f);
        }
    }
    if (int a = attribute("TEXCOORD_0"); a >= 0) {
        const AccessorView v = viewAccessor(model, a, label + " TEXCOORD_0");
        sameCount(v, "TEXCOORD_0");
        p.texcoords.resize(vertexCount);
        bool bad = false;
        for (size_t i = 0; i < vertexCount; ++i) {
            glm::vec2 uv(float(v.component(i, 0)), v.components > 1 ? float(v.component(i, 1)) : 0.f);
            if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0.f), bad = true;
            p.texcoords[i] = uv;
        }
        if (bad) s.warnings.push_back(label + ": non-finite TEXCOORD_0 values were replaced by 0");
    }
    if (int a = attribute("COLOR_0"); a >= 0) {
        const AccessorView v = viewAccessor(model, a, label + " COLOR_0");
        sameCount(v, "COLOR_0");
        p.colors.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) {
            glm::vec4 c(1.f);
            for (int k = 0; k < std::min(v.components, 4); ++k) c[k] = float(v.component(i, k));
            p.colors[i] = c;
        }
    }
    if (int a = attribute("_LEAF_ID"); a >= 0) {
        const AccessorView v = viewAccessor(model, a, label + " _LEAF_ID");
        sameCount(v, "_LEAF_ID");
        p.leafIds.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) p.leafIds[i] = v.integer(i);
        *hadLeafIds = true;
    }
    const int aoFront = attribute("_CANOPY_AO"), aoBack = attribute("_CANOPY_AO_BACK"), visibility = attribute("_CANOPY_VISIBILITY");
    if (aoFront >= 0) {
        const AccessorView v = viewAccessor(model, aoFront, label + " _CANOPY_AO");
        sameCount(v, "_CANOPY_AO");
        readVec3s(v, p.ambientFront);
    } else if (aoBack >= 0 && attribute("COLOR_0") >= 0) {
        // Our own export writes the front term to COLOR_0 when the primitive had none.
        p.ambientFront.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) p.ambientFront[i] = glm::vec3(p.colors[i]);
    }
    if (aoBack >= 0) {
        const AccessorView v = viewAccessor(model, aoBack, label + " _CANOPY_AO_BACK");
        sameCount(v, "_CANOPY_AO_BACK");
        readVec3s(v, p.ambientBack);
    }
    if (visibility >= 0) {
        const AccessorView v = viewAccessor(model, visibility, label + " _CANOPY_VISIBILITY");
        sameCount(v, "_CANOPY_VISIBILITY");
        p.visibility.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i)
            p.visibility[i] = glm::vec2(float(v.component(i, 0)), v.components > 1 ? float(v.component(i, 1)) : 0.f);
    }

    // Indices (or the implicit 0..n-1 of a non-indexed primitive).
    if (gp.indices >= 0) {
        const AccessorView v = viewAccessor(model, gp.indices, label + " indices");
        if (v.components != 1 || (v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                  v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                  v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
            throw LoadError{label + ": indices must be SCALAR unsigned byte/short/int"};
        p.indices.resize(v.count);
        for (size_t i = 0; i < v.count; ++i) {
            const uint32_t idx = v.integer(i);
            if (idx >= vertexCount)
                throw LoadError{label + ": index " + std::to_string(idx) + " at position " + std::to_string(i) + " is out of range (" +
                                std::to_string(vertexCount) + " vertices)"};
            p.indices[i] = idx;
        }
    } else {
        p.indices.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) p.indices[i] = uint32_t(i);
    }
    *flattened += p.indices.size();
    if (*flattened > kMaxSceneVertices)
        throw LoadError{label + ": the flattened scene exceeds " + std::to_string(kMaxSceneVertices) +
                        " vertices and indices (too many node instances of large meshes)"};
    if (p.indices.size() % 3 != 0) {
        s.warnings.push_back(label + ": index count " + std::to_string(p.indices.size()) + " is not a multiple of 3; the rest is dropped");
        p.indices.resize(p.indices.size() / 3 * 3);
    }
    // A mirroring transform turns counter-clockwise into clockwise: restore CCW = front.
    if (glm::determinant(glm::dmat3(world)) < 0.0)
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) std::swap(p.indices[t + 1], p.indices[t + 2]);
    if (p.surface != SurfaceClass::Foliage) p.leafIds.clear();
    s.primitives.push_back(std::move(p));
}

void loadInto(const std::vector<unsigned char>& bytes, const std::string& path, const LoadOptions& options, scene::Scene& s) {
    tinygltf::Model model;
    ImageLoadState images;
    images.decode = options.loadTextures;
    images.warnings = &s.warnings;
    std::string problem;
    if (!options.loadTextures) images.decode = false;
    if (!parseModel(bytes, path, &images, &model, &s.warnings, &problem)) throw LoadError{problem};
    images.encoded.clear();  // not needed when loading

    // Textures: one Scene::Texture per decoded glTF image.
    std::vector<int> imageToTexture(model.images.size(), -1);
    if (options.loadTextures) {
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
    }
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

    bool hadLeafIds = false;
    size_t flattened = 0;  // vertices + indices of every primitive so far (kMaxSceneVertices)
    for (const Instance& inst : sceneInstances(model)) {
        const int meshIndex = model.nodes[size_t(inst.node)].mesh;
        if (size_t(meshIndex) >= model.meshes.size())
            throw LoadError{"node " + std::to_string(inst.node) + " names mesh " + std::to_string(meshIndex) + " which does not exist"};
        for (size_t pi = 0; pi < model.meshes[size_t(meshIndex)].primitives.size(); ++pi)
            loadPrimitive(model, inst, meshIndex, int(pi), options, defaultMaterial, s, &hadLeafIds, &flattened);
    }
    scene::splitLeaves(s, hadLeafIds);
}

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

// Everything into buffer 0 (a GLB has one BIN chunk; a .gltf gets one data URI), images included.
void consolidateBuffers(tinygltf::Model& model, const ImageLoadState& images) {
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

void saveInto(const std::string& inputPath, const scene::Scene& s, const std::string& outputPath) {
    const std::string ext = lowerExtension(outputPath);
    if (ext != ".glb" && ext != ".gltf") throw LoadError{"output must end in .glb or .gltf"};
    tinygltf::Model model;
    ImageLoadState images;
    images.decode = false;  // keep the original encoded bytes: no re-encoding, no quality loss
    std::string problem;
    std::vector<unsigned char> bytes;
    if (!readRegularFile(inputPath, &bytes, &problem) || !parseModel(bytes, inputPath, &images, &model, nullptr, &problem))
        throw LoadError{problem};

    const auto hasBake = [](const scene::Primitive& p) {
        return p.surface == SurfaceClass::Foliage && !(p.ambientFront.empty() && p.ambientBack.empty() && p.visibility.empty());
    };
    // A mesh drawn by several nodes has one set of vertex attributes, but every instance sits elsewhere in
    // the crown and bakes to its own values. The first node keeps the mesh; every further node gets its
    // own copy (its primitives share the input's accessors, only the baked attributes differ), so each
    // instance keeps its own ambient term. A node reached twice through a shared parent (a DAG) is one
    // node in the file: its first instance wins.
    std::map<std::pair<int, int>, int> meshOfInstance;  // (input mesh, node) -> mesh written for that node
    std::map<int, int> meshOwner;                       // input mesh -> node that keeps it
    for (const scene::Primitive& p : s.primitives) {
        if (!hasBake(p)) continue;
        if (p.gltfMesh < 0 || size_t(p.gltfMesh) >= model.meshes.size() || p.gltfPrimitive < 0 ||
            size_t(p.gltfPrimitive) >= model.meshes[size_t(p.gltfMesh)].primitives.size() || p.gltfNode < 0 ||
            size_t(p.gltfNode) >= model.nodes.size() || model.nodes[size_t(p.gltfNode)].mesh != p.gltfMesh)
            throw LoadError{"primitive '" + p.name + "' does not come from this glTF file"};
        if (meshOfInstance.count({p.gltfMesh, p.gltfNode})) continue;
        if (meshOwner.emplace(p.gltfMesh, p.gltfNode).second) {
            meshOfInstance[{p.gltfMesh, p.gltfNode}] = p.gltfMesh;
            continue;
        }
        tinygltf::Mesh copy = model.meshes[size_t(p.gltfMesh)];
        copy.name += (copy.name.empty() ? "" : " ") + std::string("(node ") + std::to_string(p.gltfNode) + ")";
        model.meshes.push_back(std::move(copy));
        const int copied = int(model.meshes.size() - 1);
        model.nodes[size_t(p.gltfNode)].mesh = copied;
        meshOfInstance[{p.gltfMesh, p.gltfNode}] = copied;
    }
    std::map<std::pair<int, int>, bool> done;  // (mesh written, primitive): first instance wins
    for (const scene::Primitive& p : s.primitives) {
        if (!hasBake(p)) continue;
        const int meshIndex = meshOfInstance.at({p.gltfMesh, p.gltfNode});
        if (done[{meshIndex, p.gltfPrimitive}]) continue;
        done[{meshIndex, p.gltfPrimitive}] = true;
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
            // COLOR_0 is the portable place for it (viewers show it); keep an existing COLOR_0 intact.
            // A COLOR_0 next to _CANOPY_AO_BACK without _CANOPY_AO is a front term we wrote before.
            const bool hasColor = gp.attributes.count("COLOR_0") != 0;
            const bool colorIsOurs = hasColor && gp.attributes.count("_CANOPY_AO_BACK") && !gp.attributes.count("_CANOPY_AO");
            if (!hasColor || colorIsOurs) {
                gp.attributes["COLOR_0"] = appendFloatAccessor(model, p.ambientFront, TINYGLTF_TYPE_VEC3, "COLOR_0");
                gp.attributes.erase("_CANOPY_AO");  // a stale copy would win when reading back
            } else {
                gp.attributes["_CANOPY_AO"] = appendFloatAccessor(model, p.ambientFront, TINYGLTF_TYPE_VEC3, "_CANOPY_AO");
            }
        }
        if (!p.ambientBack.empty())
            gp.attributes["_CANOPY_AO_BACK"] = appendFloatAccessor(model, p.ambientBack, TINYGLTF_TYPE_VEC3, "_CANOPY_AO_BACK");
        if (!p.visibility.empty())
            gp.attributes["_CANOPY_VISIBILITY"] = appendFloatAccessor(model, p.visibility, TINYGLTF_TYPE_VEC2, "_CANOPY_VISIBILITY");
    }
    ensurePositionBounds(model, inputPath);
    consolidateBuffers(model, images);

    std::error_code ec;
    if (fs::is_directory(outputPath, ec)) throw LoadError{"output is a directory"};
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(&writeImageCallback, nullptr);
    const bool binary = ext == ".glb";
    std::string writeProblem;
    const bool written = files::writeAtomically(
        outputPath,
        [&](const std::string& temp, std::string* why) {
            if (writer.WriteGltfSceneToFile(&model, temp, /*embedImages*/ true, /*embedBuffers*/ true, /*prettyPrint*/ !binary, binary))
                return true;
            *why = "could not write " + temp;
            return false;
        },
        &writeProblem);
    // saveScene puts the output path before the problem; the helper's own messages already start with it.
    if (!written)
        throw LoadError{writeProblem.rfind(outputPath + ": ", 0) == 0 ? writeProblem.substr(outputPath.size() + 2) : writeProblem};
}

}  // namespace

Result loadScene(const std::string& path, const LoadOptions& options, scene::Scene* out, std::string* error) {
    if (!out) {
        if (error) *error = path + ": no output scene given";
        return Result::InvalidArgument;
    }
    try {
        scene::Scene s;
        s.source = path;
        std::vector<unsigned char> bytes;
        std::string problem;
        if (!readRegularFile(path, &bytes, &problem)) throw LoadError{problem};
        loadInto(bytes, path, options, s);
        *out = std::move(s);
        return Result::Success;
    } catch (const LoadError& e) {
        if (error) *error = path + ": " + e.message;
    } catch (const std::bad_alloc&) {
        if (error) *error = path + ": out of memory while loading";
        return Result::OutOfHostMemory;
    } catch (const std::exception& e) {
        if (error) *error = path + ": " + e.what();
    } catch (...) {
        if (error) *error = path + ": unknown failure while loading";
    }
    return Result::InvalidArgument;
}

Result loadSceneFromMemory(const void* data, size_t size, const std::string& name, const LoadOptions& options, scene::Scene* out,
                           std::string* error) {
    if (!out || (!data && size)) {
        if (error) *error = name + ": " + (out ? "no input bytes given" : "no output scene given");
        return Result::InvalidArgument;
    }
    try {
        scene::Scene s;
        s.source = name;
        const auto* begin = static_cast<const unsigned char*>(data);
        const std::vector<unsigned char> bytes(begin, begin + size);
        loadInto(bytes, name, options, s);
        *out = std::move(s);
        return Result::Success;
    } catch (const LoadError& e) {
        if (error) *error = name + ": " + e.message;
    } catch (const std::bad_alloc&) {
        if (error) *error = name + ": out of memory while loading";
        return Result::OutOfHostMemory;
    } catch (const std::exception& e) {
        if (error) *error = name + ": " + e.what();
    } catch (...) {
        if (error) *error = name + ": unknown failure while loading";
    }
    return Result::InvalidArgument;
}

Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, std::string* error) {
    try {
        saveInto(inputPath, scene, outputPath);
        return Result::Success;
    } catch (const LoadError& e) {
        if (error) *error = outputPath + ": " + e.message + " (input " + inputPath + ")";
    } catch (const std::bad_alloc&) {
        if (error) *error = outputPath + ": out of memory while saving";
        return Result::OutOfHostMemory;
    } catch (const std::exception& e) {
        if (error) *error = outputPath + ": " + e.what();
    } catch (...) {
        if (error) *error = outputPath + ": unknown failure while saving";
    }
    return Result::InvalidArgument;
}

}  // namespace canopy::gltf
