// glTF 2.0 import/export for the CPU scene model, on top of tinygltf (Debian's compiled library:
// no TINYGLTF_IMPLEMENTATION here). tinygltf parses the JSON and resolves buffers and images; every
// accessor is bounds-checked here before a byte is read, because tinygltf does not.
#include <canopy/gltf.h>

#include <tiny_gltf.h>

#include "gltf_internal.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>
#include <unistd.h>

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

using json = nlohmann::json;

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

// Parses `bytes` (the contents of `path`) into `model`. Fails with a message for invalid files.
bool parseModel(const std::vector<unsigned char>& bytes, const std::string& path, ImageLoadState* images, tinygltf::Model* model,
                std::vector<std::string>* warnings, std::string* problem, json* documentOut = nullptr) {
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
    int instance;  // EXT_mesh_gpu_instancing instance, -1 = the node itself
    glm::dmat4 world;
};

// A node's EXT_mesh_gpu_instancing instances as TRS-only nodes (empty without the extension).
std::vector<tinygltf::Node> gpuInstances(const tinygltf::Model& model, int node) {
    const tinygltf::Node& n = model.nodes[size_t(node)];
    const auto it = n.extensions.find("EXT_mesh_gpu_instancing");
    if (it == n.extensions.end() || !it->second.IsObject() || !it->second.Has("attributes")) return {};
    const tinygltf::Value& attributes = it->second.Get("attributes");
    const std::string at = "nodes[" + std::to_string(node) + "].extensions.EXT_mesh_gpu_instancing.attributes.";
    size_t count = 0;
    bool any = false;
    AccessorView views[3];
    const char* names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
    for (int k = 0; k < 3; ++k) {
        if (!attributes.Has(names[k]) || !attributes.Get(names[k]).IsNumber()) continue;
        views[k] = viewAccessor(model, int(attributes.Get(names[k]).GetNumberAsDouble()), at + names[k]);
        if (views[k].components != (k == 1 ? 4 : 3)) throw LoadError{at + names[k] + ": must be " + (k == 1 ? "VEC4" : "VEC3")};
        if (any && views[k].count != count)
            throw LoadError{at + names[k] + ": " + std::to_string(views[k].count) + " instances, the other attributes have " +
                            std::to_string(count)};
        count = views[k].count;
        any = true;
    }
    if (!any) return {};
    if (count > kMaxInstances)
        throw LoadError{at.substr(0, at.size() - 12) + ": " + std::to_string(count) + " instances exceed the limit of " +
                        std::to_string(kMaxInstances)};
    std::vector<tinygltf::Node> out(count);
    for (size_t i = 0; i < count; ++i) {
        tinygltf::Node& trs = out[i];
        if (views[0].count) trs.translation = {views[0].component(i, 0), views[0].component(i, 1), views[0].component(i, 2)};
        if (views[1].count)
            trs.rotation = {views[1].component(i, 0), views[1].component(i, 1), views[1].component(i, 2), views[1].component(i, 3)};
        if (views[2].count) trs.scale = {views[2].component(i, 0), views[2].component(i, 1), views[2].component(i, 2)};
    }
    return out;
}

void requireFinite(const glm::dmat4& m, const std::string& what) {
    for (int k = 0; k < 16; ++k)
        if (!std::isfinite(m[k / 4][k % 4])) throw LoadError{what + " has a non-finite transform"};
}

void collectInstances(const tinygltf::Model& model, int node, const glm::dmat4& parent, std::vector<char>& onPath,
                      std::vector<Instance>& out, size_t depth) {
    if (node < 0 || size_t(node) >= model.nodes.size()) throw LoadError{"node " + std::to_string(node) + " does not exist"};
    if (depth > kMaxNodeDepth) throw LoadError{"node hierarchy deeper than " + std::to_string(kMaxNodeDepth) + " levels"};
    if (onPath[size_t(node)]) throw LoadError{"node " + std::to_string(node) + " is its own ancestor (cycle in the node hierarchy)"};
    onPath[size_t(node)] = 1;
    const tinygltf::Node& n = model.nodes[size_t(node)];
    const glm::dmat4 world = parent * localMatrix(n);
    requireFinite(world, "node " + std::to_string(node));
    if (n.mesh >= 0) {
        const std::vector<tinygltf::Node> instances = gpuInstances(model, node);
        if (instances.empty()) out.push_back({node, -1, world});
        for (size_t i = 0; i < instances.size() && out.size() <= kMaxInstances; ++i) {
            out.push_back({node, int(i), world * localMatrix(instances[i])});
            requireFinite(out.back().world, "node " + std::to_string(node) + " EXT_mesh_gpu_instancing instance " + std::to_string(i));
        }
    }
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
        if (auto it = gm.extensions.find("KHR_materials_diffuse_transmission"); it != gm.extensions.end()) {
            m.hasTransmission = true;
            double f = 0.0;  // the extension's default
            if (it->second.IsObject() && it->second.Has("diffuseTransmissionFactor") &&
                it->second.Get("diffuseTransmissionFactor").IsNumber())
                f = it->second.Get("diffuseTransmissionFactor").GetNumberAsDouble();
            m.transparency = std::isfinite(f) ? float(std::clamp(f, 0.0, 1.0)) : 0.f;
        }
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

// The scale a Canopy-written COLOR_0 was divided by (accessors[i].extras.canopy.scale), 1 otherwise.
float colorScaleOf(const json& document, int accessor) {
    const json* scale = member(member(member(element(member(&document, "accessors"), accessor), "extras"), "canopy"), "scale");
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

    bool hadLeafIds = false;
    size_t flattened = 0;  // vertices + indices of every primitive so far (kMaxSceneVertices)
    for (const Instance& inst : sceneInstances(model)) {
        const int meshIndex = model.nodes[size_t(inst.node)].mesh;
        if (size_t(meshIndex) >= model.meshes.size())
            throw LoadError{"node " + std::to_string(inst.node) + " names mesh " + std::to_string(meshIndex) + " which does not exist"};
        for (size_t pi = 0; pi < model.meshes[size_t(meshIndex)].primitives.size(); ++pi)
            loadPrimitive(model, document, inst, meshIndex, int(pi), defaultMaterial, s, &hadLeafIds, &flattened);
    }
    loadBakeSettings(document, s);
    scene::classifyScene(s, options.rules);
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
            copy.name += (copy.name.empty() ? "" : " ") + std::string("(node ") + std::to_string(p.gltfNode) +
                         (p.gltfInstance >= 0 ? " instance " + std::to_string(p.gltfInstance) : std::string()) + ")";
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

// A file written beside the output under a temporary name, renamed into place with it.
struct SideFile {
    fs::path temp, final;
};

fs::path temporaryBeside(const fs::path& final) {
    return final.parent_path() / ("." + final.filename().string() + ".tmp" + std::to_string(::getpid()));
}

void writeSideFile(const fs::path& final, const unsigned char* data, size_t size, std::vector<SideFile>& files) {
    std::error_code ec;
    if (!final.parent_path().empty()) fs::create_directories(final.parent_path(), ec);
    const fs::path temp = temporaryBeside(final);
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (out && size) out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    if (out) out.close();
    if (!out) {
        fs::remove(temp, ec);
        throw LoadError{"could not write " + temp.string()};
    }
    files.push_back({temp, final});
}

// The .gltf JSON with buffer 0 written as FINAL_STEM.bin beside it, and the input's external images
// copied beside it (under their relative URIs) unless they already are the same files.
std::string gltfTextAndSideFiles(tinygltf::Model& model, const ImageLoadState& images, const std::vector<int>& external,
                                 const std::string& inputPath, const fs::path& finalPath, std::vector<SideFile>& files) {
    const fs::path outDir = finalPath.parent_path(), inDir = fs::path(inputPath).parent_path();
    const std::string binName = finalPath.stem().string() + ".bin";
    std::vector<unsigned char> bin;
    std::swap(bin, model.buffers[0].data);
    const size_t binBytes = bin.size();
    writeSideFile(outDir / binName, bin.data(), bin.size(), files);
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
        writeSideFile(outDir / relative, bytes.data(), bytes.size(), files);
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

void removeSideFiles(const std::vector<SideFile>& files) {
    std::error_code ec;
    for (const SideFile& f : files) fs::remove(f.temp, ec);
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
                                        sideFiles);
        } catch (...) {
            removeSideFiles(sideFiles);
            throw;
        }
    }
    const fs::path temp = out.parent_path() / (out.filename().string() + ".tmp" + std::to_string(::getpid()));
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(&writeImageCallback, nullptr);
    bool ok = false;
    try {
        if (binary) {
            ok = writer.WriteGltfSceneToFile(&model, temp.string(), /*embedImages*/ true, /*embedBuffers*/ true, /*prettyPrint*/ false, binary);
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
        throw LoadError{"could not write " + temp.string()};
    }
    if (options.sideFiles) {
        for (const SideFile& f : sideFiles) options.sideFiles->emplace_back(f.temp.string(), f.final.string());
    } else {
        for (const SideFile& f : sideFiles) {
            fs::rename(f.temp, f.final, ec);
            if (ec) {
                fs::remove(temp, ec);
                removeSideFiles(sideFiles);
                throw LoadError{"could not rename " + f.temp.string() + " into place: " + ec.message()};
            }
        }
    }
    fs::rename(temp, out, ec);
    if (ec) {
        fs::remove(temp, ec);
        if (!options.sideFiles) removeSideFiles(sideFiles);
        throw LoadError{"could not rename the temporary file into place: " + ec.message()};
    }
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
    return saveScene(inputPath, scene, outputPath, SaveOptions{}, error);
}

Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, const SaveOptions& options,
                 std::string* error) {
    try {
        saveInto(inputPath, scene, outputPath, options);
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
