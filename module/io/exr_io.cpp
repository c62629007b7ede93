// OpenEXR I/O (OpenEXR 3 C++ API). Every OpenEXR exception is caught and turned into a message
// naming the file; input is checked for existence, type and magic before OpenEXR opens it.
#include <canopy/atomic_file.h>
#include <canopy/exr.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>
#include <ImfVersion.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <vector>

namespace canopy::exr {

namespace {

namespace fs = std::filesystem;

Result fail(std::string* error, const std::string& path, const std::string& problem) {
    if (error) *error = path + ": " + problem;
    return Result::InvalidArgument;
}

// Canopy's limits on what a file may make OpenEXR allocate. Pixels: 2^26 = 1 GiB of RGBA floats;
// decoded channels: the same 1 GiB; one chunk (the lines OpenEXR decodes together, or one tile),
// which OpenEXR allocates once per worker when the file is opened: 256 MiB (a 2^20-wide RGBA float
// ZIP image is exactly that).
constexpr int64_t kMaxSide = int64_t(1) << 20;
constexpr int64_t kMaxPixels = int64_t(1) << 26;
constexpr uint64_t kMaxDecodedBytes = uint64_t(1) << 30;
constexpr uint64_t kMaxChunkBytes = uint64_t(1) << 28;
constexpr size_t kMaxHeaderBytes = 16u << 20;
// Version-field flags (OpenEXR file layout): single-part tiled, "non-image" (deep), multi-part.
constexpr uint32_t kTiledFlag = 0x200, kDeepFlag = 0x800, kMultiPartFlag = 0x1000;

struct ChannelFacts {
    int32_t pixelType = 0;  // 0 UINT, 1 HALF, 2 FLOAT
    int32_t xSampling = 1, ySampling = 1;
};

// What OpenEXR will see in the header. The defaults are Imf::Header()'s, which InputFile keeps for
// any attribute the file leaves out.
struct HeaderFacts {
    uint32_t flags = 0;
    int64_t width = 64, height = 64;
    int compression = Imf::ZIP_COMPRESSION;
    std::vector<ChannelFacts> channels;
    bool hasTiles = false;
    uint32_t tileWidth = 0, tileHeight = 0;
};

uint32_t u32At(const char* p) {
    uint32_t v = 0;
    for (int k = 3; k >= 0; --k) v = (v << 8) | uint8_t(p[k]);
    return v;
}
int32_t i32At(const char* p) { return int32_t(u32At(p)); }

// A NUL-terminated name of at most 255 characters (OpenEXR's Name::MAX_LENGTH) at bytes[*at..end).
bool readName(const char* bytes, size_t end, size_t* at, std::string* out) {
    out->clear();
    while (*at < end && bytes[*at] != 0 && out->size() < 255) out->push_back(bytes[(*at)++]);
    if (*at >= end || bytes[*at] != 0) return false;
    ++*at;
    return true;
}

// The value sizes of the attribute types OpenEXR reads field by field, whatever size the file declares.
size_t fixedValueSize(const std::string& type) {
    static const std::pair<const char*, size_t> kSizes[] = {
        {"box2i", 16},   {"box2f", 16}, {"compression", 1}, {"lineOrder", 1}, {"envmap", 1},  {"deepImageState", 1},
        {"int", 4},      {"float", 4},  {"double", 8},      {"rational", 8},  {"v2i", 8},     {"v2f", 8},
        {"v2d", 16},     {"v3i", 12},   {"v3f", 12},        {"v3d", 24},      {"m33f", 36},   {"m33d", 72},
        {"m44f", 64},    {"m44d", 128}, {"chromaticities", 32}, {"keycode", 28}, {"timecode", 8}, {"tiledesc", 9}};
    for (const auto& [name, bytes] : kSizes)
        if (type == name) return bytes;
    return 0;
}

// The header bytes (up to kMaxHeaderBytes) and the read position of the walk.
struct HeaderBytes {
    const char* data;
    size_t size;
    size_t at;
};

// OpenEXR reads a channel list record by record up to an empty name, whatever its declared size,
// and goes on with the next attribute from there; so does this walk.
bool readChannelList(HeaderBytes* b, std::vector<ChannelFacts>* channels) {
    channels->clear();
    std::string name;
    while (true) {
        if (!readName(b->data, b->size, &b->at, &name)) return false;
        if (name.empty()) return true;
        if (b->at + 16 > b->size) return false;
        channels->push_back({i32At(b->data + b->at), i32At(b->data + b->at + 8), i32At(b->data + b->at + 12)});
        b->at += 16;
    }
}

// OpenEXR reads strings (each with its own length, allocated at that length) until it has read
// the declared size.
bool readStringVector(HeaderBytes* b, size_t declared) {
    for (size_t read = 0; read < declared;) {
        if (b->at + 4 > b->size) return false;
        const int32_t length = i32At(b->data + b->at);
        if (length < 0 || uint64_t(length) > b->size - b->at - 4) return false;
        b->at += 4 + size_t(length);
        read += 4 + size_t(length);
    }
    return true;
}

// Advances past one attribute value the way OpenEXR reads it (so the walk meets the same next
// attribute as OpenEXR), noting the facts the size checks need. False: OpenEXR would read or
// allocate past the end of the file (or of the walked header).
bool readAttribute(const std::string& name, const std::string& type, size_t declared, HeaderBytes* b, HeaderFacts* facts) {
    const char* v = b->data + b->at;
    const size_t left = b->size - b->at;
    if (type == "chlist") {
        std::vector<ChannelFacts> channels;
        if (!readChannelList(b, &channels)) return false;
        if (name == "channels") facts->channels = std::move(channels);
        return true;
    }
    if (type == "stringvector") return readStringVector(b, declared);
    size_t consumed = declared;
    if (const size_t fixed = fixedValueSize(type); fixed != 0) consumed = fixed;
    if (type == "floatvector") consumed = declared / 4 * 4;
    if (type == "preview") {
        if (left < 8) return false;
        const uint64_t bytes = 8 + uint64_t(u32At(v)) * u32At(v + 4) * 4;  // OpenEXR allocates width x height RGBA8
        if (bytes > left) return false;
        consumed = size_t(bytes);
    }
    if (consumed > left) return false;
    if (type == "box2i" && name == "dataWindow") {
        facts->width = int64_t(i32At(v + 8)) - i32At(v) + 1;
        facts->height = int64_t(i32At(v + 12)) - i32At(v + 4) + 1;
    } else if (type == "compression" && name == "compression") {
        facts->compression = uint8_t(v[0]);
    } else if (type == "tiledesc" && name == "tiles") {
        facts->hasTiles = true;
        facts->tileWidth = u32At(v);
        facts->tileHeight = u32At(v + 4);
    }
    b->at += consumed;
    return true;
}

// Walks the header without OpenEXR, because OpenEXR trusts it: Imf::InputFile allocates each
// attribute's declared size (up to 2 GiB for a 60-byte hostile file) and sizes line buffers from
// the dataWindow and channel list in its constructor. Layout: magic, version, then attributes
// "name\0type\0", int32 size, data; an empty name ends the header. Returns a problem ("" = fine).
std::string walkHeader(const std::string& path, HeaderFacts* facts) {
    std::error_code ec;
    const uintmax_t fileBytes = fs::file_size(path, ec);
    if (ec) return "cannot tell the file's size";
    const size_t n = size_t(std::min<uintmax_t>(fileBytes, kMaxHeaderBytes));
    const bool wholeFile = n == fileBytes;
    std::vector<char> head(n);
    std::ifstream in(path, std::ios::binary);
    if (n < 8 || !in.read(head.data(), std::streamsize(n))) return "truncated EXR header (no version field)";
    facts->flags = u32At(head.data() + 4);
    const auto cutOff = [&](const std::string& problem) {
        return wholeFile ? "truncated or corrupt EXR header (" + problem + ")"
                         : "EXR header larger than " + std::to_string(kMaxHeaderBytes >> 20) + " MiB (not supported)";
    };
    HeaderBytes b{head.data(), n, 8};
    std::string name, type;
    while (true) {
        if (!readName(b.data, n, &b.at, &name)) return cutOff("an attribute name runs past the end or over 255 characters");
        if (name.empty()) return "";  // end of the header
        if (!readName(b.data, n, &b.at, &type) || b.at + 4 > n) return cutOff("attribute '" + name + "' is cut off");
        const int32_t size = i32At(b.data + b.at);
        b.at += 4;
        if (size < 0 || (wholeFile && b.at + size_t(size) > n))
            return "corrupt EXR header: attribute '" + name + "' declares " + std::to_string(size) + " bytes, more than the file holds";
        if (!readAttribute(name, type, size_t(size), &b, facts))
            return wholeFile ? "corrupt EXR header: attribute '" + name + "' (" + type + ") reads past the end of the file" : cutOff("");
    }
}

bool dataWindowAcceptable(int64_t w, int64_t h) { return w > 0 && h > 0 && w <= kMaxSide && h <= kMaxSide && w * h <= kMaxPixels; }

std::string unsupportedDataWindow(int64_t w, int64_t h) {
    return "unsupported data window " + std::to_string(w) + "x" + std::to_string(h) + " (at most 2^26 pixels, 2^20 per side)";
}

// Scan lines OpenEXR decodes together for each compression (unknown methods: the largest).
uint64_t linesPerChunk(int compression) {
    switch (compression) {
        case Imf::NO_COMPRESSION:
        case Imf::RLE_COMPRESSION:
        case Imf::ZIPS_COMPRESSION: return 1;
        case Imf::ZIP_COMPRESSION:
        case Imf::PXR24_COMPRESSION: return 16;
        case Imf::PIZ_COMPRESSION:
        case Imf::B44_COMPRESSION:
        case Imf::B44A_COMPRESSION:
        case Imf::DWAA_COMPRESSION: return 32;
        default: return 256;
    }
}

// The header's sizes against Canopy's limits and against the file's own size, before OpenEXR
// allocates anything for pixels.
std::string sizeProblem(const HeaderFacts& f, uintmax_t fileBytes) {
    if (f.flags & (kDeepFlag | kMultiPartFlag)) return "deep or multi-part EXR files are not supported (single-part scan-line or tiled only)";
    if (!dataWindowAcceptable(f.width, f.height)) return unsupportedDataWindow(f.width, f.height);
    // Bytes of one pixel row and of the whole image as OpenEXR decodes them (a subsampled channel
    // has w / xSampling samples, one more at most for an unaligned window).
    uint64_t bytesPerPixel = 0, bytesPerRow = 0, decodedBytes = 0;
    for (const ChannelFacts& c : f.channels) {
        const uint64_t sampleBytes = c.pixelType == 1 ? 2 : 4;
        bytesPerPixel += sampleBytes;
        const int64_t xs = std::max(c.xSampling, 1), ys = std::max(c.ySampling, 1);
        const uint64_t columns = uint64_t(xs == 1 ? f.width : f.width / xs + 1), rows = uint64_t(ys == 1 ? f.height : f.height / ys + 1);
        bytesPerRow += sampleBytes * columns;
        decodedBytes += sampleBytes * columns * rows;
    }
    if (decodedBytes > kMaxDecodedBytes)
        return "the " + std::to_string(f.channels.size()) + " channels of a " + std::to_string(f.width) + "x" + std::to_string(f.height) +
               " image take " + std::to_string(decodedBytes) + " bytes decoded (at most 1 GiB)";
    const bool tiled = (f.flags & kTiledFlag) || f.hasTiles;
    if (tiled && (f.tileWidth == 0 || f.tileHeight == 0 || f.tileWidth > kMaxSide || f.tileHeight > kMaxSide))
        return "unsupported tile size " + std::to_string(f.tileWidth) + "x" + std::to_string(f.tileHeight);
    const uint64_t chunkBytes = tiled ? uint64_t(f.tileWidth) * f.tileHeight * bytesPerPixel
                                      : bytesPerRow * linesPerChunk(f.compression);
    if (chunkBytes > kMaxChunkBytes)
        return "one " + std::string(tiled ? "tile" : "chunk of scan lines") + " takes " + std::to_string(chunkBytes) +
               " bytes decoded (at most 256 MiB)";
    // A few hundred header bytes can declare gigabytes of pixels; deflate (ZIP, PIZ, PXR24) cannot
    // compress more than ~1032:1, so a file far smaller than that bound is corrupt. DWA (lossy DCT
    // + deflate) gets a looser bound. Every chunk also needs its 8-byte entry in the offset table.
    const bool dwa = f.compression == Imf::DWAA_COMPRESSION || f.compression == Imf::DWAB_COMPRESSION;
    const uint64_t chunks = tiled ? ((uint64_t(f.width) + f.tileWidth - 1) / f.tileWidth) * ((uint64_t(f.height) + f.tileHeight - 1) / f.tileHeight)
                                  : (uint64_t(f.height) + linesPerChunk(f.compression) - 1) / linesPerChunk(f.compression);
    const uint64_t minimumBytes = std::max(decodedBytes / (dwa ? 65536 : 1032), chunks * 8);
    if (fileBytes < minimumBytes)
        return "truncated or corrupt EXR: " + std::to_string(fileBytes) + " bytes cannot hold a " + std::to_string(f.width) + "x" +
               std::to_string(f.height) + " image";
    return "";
}

}  // namespace

Result writeExr(const std::string& path, uint32_t width, uint32_t height, uint32_t channels, const float* data,
                const char* const* channelNames, std::string* error) {
    if (width == 0 || height == 0) return fail(error, path, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
    if (width > (1u << 20) || height > (1u << 20) || uint64_t(width) * height > (uint64_t(1) << 31))
        return fail(error, path, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is too large");
    if (channels < 1 || channels > kMaxChannels || (!channelNames && channels > 4))
        return fail(error, path, "channel count " + std::to_string(channels) + " is not 1.." +
                                     std::to_string(channelNames ? kMaxChannels : 4u) + (channelNames ? "" : " (unnamed channels)"));
    if (!data) return fail(error, path, "no pixel data given");
    static const char* const kDefaultNames[4] = {"R", "G", "B", "A"};
    std::set<std::string> seen;
    for (uint32_t c = 0; c < channels; ++c) {
        const char* name = channelNames ? channelNames[c] : kDefaultNames[c];
        if (!name || !*name) return fail(error, path, "channel " + std::to_string(c) + " has no name");
        if (!seen.insert(name).second) return fail(error, path, std::string("channel name '") + name + "' is used twice");
    }
    std::error_code ec;
    if (fs::is_directory(path, ec)) return fail(error, path, "is a directory");
    std::string problem;
    const bool written = files::writeAtomically(
        path,
        [&](const std::string& temp, std::string* why) {
            try {
                Imf::Header header(static_cast<int>(width), static_cast<int>(height));
                header.compression() = Imf::ZIP_COMPRESSION;  // lossless
                Imf::FrameBuffer frame;
                const size_t xStride = sizeof(float) * channels, yStride = xStride * width;
                for (uint32_t c = 0; c < channels; ++c) {
                    const char* name = channelNames ? channelNames[c] : kDefaultNames[c];
                    header.channels().insert(name, Imf::Channel(Imf::FLOAT));
                    frame.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(data + c)), xStride, yStride));
                }
                Imf::OutputFile file(temp.c_str(), header);
                file.setFrameBuffer(frame);
                file.writePixels(int(height));
                return true;  // the file is closed (and flushed) when `file` goes, before the rename
            } catch (const std::exception& e) {
                *why = path + ": could not write EXR: " + e.what();
            } catch (...) {
                *why = path + ": could not write EXR (unknown failure)";
            }
            return false;
        },
        &problem);
    if (written) return Result::Success;
    if (error) *error = problem;
    return Result::InvalidArgument;
}

namespace {

// OpenEXR's own reading of the header alone (Imf::Header::readFrom, which allocates only the
// attributes, each bounded by walkHeader) must agree with the walk on what sized the checks: if
// it does not, the walk has misread the file and its checks prove nothing.
Result checkHeaderAsOpenExrReadsIt(const std::string& path, const HeaderFacts& facts, std::string* error) {
    try {
        Imf::StdIFStream stream(path.c_str());
        stream.seekg(8);
        int version = int(facts.flags);
        Imf::Header header;
        header.readFrom(stream, version);
        const Imath::Box2i dw = header.dataWindow();
        const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
        size_t channels = 0;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it) ++channels;
        if (w != facts.width || h != facts.height || channels != facts.channels.size())
            return fail(error, path, "corrupt EXR header: OpenEXR reads a " + std::to_string(w) + "x" + std::to_string(h) + " image of " +
                                         std::to_string(channels) + " channels where the header's sizes say " + std::to_string(facts.width) +
                                         "x" + std::to_string(facts.height) + " of " + std::to_string(facts.channels.size()));
    } catch (const std::exception& e) {
        return fail(error, path, std::string("could not read EXR header: ") + e.what());
    }
    return Result::Success;
}

// Everything checked before OpenEXR allocates anything: a regular file, the magic, the header walk.
Result checkInputFile(const std::string& path, std::string* error) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) return fail(error, path, "file not found");
    if (fs::is_directory(st)) return fail(error, path, "is a directory, not an EXR file");
    // A FIFO or device would block or never end: only regular files are opened.
    if (!fs::is_regular_file(st)) return fail(error, path, "is not a regular file (device, FIFO or socket)");
    {
        std::ifstream in(path, std::ios::binary);
        char magic[4] = {};
        if (!in.read(magic, 4)) return fail(error, path, "too short to be an EXR file");
        if (!Imf::isImfMagic(magic)) return fail(error, path, "not an OpenEXR file (bad magic number)");
    }
    HeaderFacts facts;
    if (const std::string problem = walkHeader(path, &facts); !problem.empty()) return fail(error, path, problem);
    const uintmax_t fileBytes = fs::file_size(path, ec);
    if (ec) return fail(error, path, "cannot tell the file's size");
    if (const std::string problem = sizeProblem(facts, fileBytes); !problem.empty()) return fail(error, path, problem);
    return checkHeaderAsOpenExrReadsIt(path, facts, error);
}

// The opened file: complete, and its data window within the limits.
Result checkOpenedFile(const std::string& path, Imf::InputFile& file, int64_t* width, int64_t* height, std::string* error) {
    if (!file.isComplete()) return fail(error, path, "truncated or incomplete EXR file");
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
    // Checked before opening (sizeProblem); again here on OpenEXR's own reading, as the pixel buffer's guard.
    if (!dataWindowAcceptable(w, h)) return fail(error, path, unsupportedDataWindow(w, h));
    *width = w;
    *height = h;
    return Result::Success;
}

// Opens `path` after every check and runs `read(file, dataWindow, w, h)`; OpenEXR's exceptions
// become messages naming the file.
template <typename Read>
Result readChecked(const std::string& path, std::string* error, Read&& read) {
    if (const Result r = checkInputFile(path, error); r != Result::Success) return r;
    try {
        Imf::InputFile file(path.c_str());
        int64_t w = 0, h = 0;
        if (const Result r = checkOpenedFile(path, file, &w, &h, error); r != Result::Success) return r;
        return read(file, file.header().dataWindow(), w, h);
    } catch (const std::exception& e) {
        return fail(error, path, std::string("could not read EXR: ") + e.what());
    } catch (...) {
        return fail(error, path, "could not read EXR (unknown failure)");
    }
}

}  // namespace

Result readExr(const std::string& path, uint32_t* width, uint32_t* height, std::vector<float>* rgba, std::string* error) {
    if (!width || !height || !rgba) return fail(error, path, "null output argument");
    return readChecked(path, error, [&](Imf::InputFile& file, const Imath::Box2i& dw, int64_t w, int64_t h) {
        const Imf::ChannelList& list = file.header().channels();
        auto has = [&](const char* n) { return list.findChannel(n) != nullptr; };
        // Which file channel fills each of R, G, B, A ("" = derived).
        std::string source[4];
        if (has("R") || has("Y")) {
            const std::string grey = has("R") ? "R" : "Y";
            source[0] = grey;
            source[1] = has("G") ? "G" : grey;
            source[2] = has("B") ? "B" : grey;
            // A string moved in, not assigned from a literal: GCC 12 at -O3 warns -Wrestrict inside
            // basic_string::assign(const char*) here, a false positive (GCC bug 105651).
            source[3] = has("A") ? std::string("A") : std::string();
        } else {
            int slot = 0;
            for (auto it = list.begin(); it != list.end() && slot < 4; ++it) source[slot++] = it.name();
            if (slot == 0) return fail(error, path, "the file has no channels");
            for (int s = slot; s < 3; ++s) source[s] = source[0];
        }
        std::vector<float> pixels(size_t(w) * size_t(h) * 4, 1.f);  // A defaults to 1
        Imf::FrameBuffer frame;
        // One slice per distinct source channel; repeated channels are copied afterwards.
        int slotOf[4] = {-1, -1, -1, -1};
        for (int s = 0; s < 4; ++s) {
            if (source[s].empty()) continue;
            int first = s;
            for (int k = 0; k < s; ++k)
                if (source[k] == source[s]) {
                    first = k;
                    break;
                }
            slotOf[s] = first;
            if (first != s) continue;
            frame.insert(source[s].c_str(), Imf::Slice::Make(Imf::FLOAT, pixels.data() + s, dw, 4 * sizeof(float), size_t(w) * 4 * sizeof(float)));
        }
        file.setFrameBuffer(frame);
        file.readPixels(dw.min.y, dw.max.y);
        for (size_t p = 0; p < size_t(w) * size_t(h); ++p)
            for (int s = 0; s < 4; ++s)
                if (slotOf[s] >= 0 && slotOf[s] != s) pixels[p * 4 + size_t(s)] = pixels[p * 4 + size_t(slotOf[s])];
        *width = uint32_t(w);
        *height = uint32_t(h);
        *rgba = std::move(pixels);
        return Result::Success;
    });
}

Result readExrChannels(const std::string& path, const std::vector<std::string>& names, uint32_t* width, uint32_t* height,
                       std::vector<float>* data, std::string* error) {
    if (!width || !height || !data || names.empty()) return fail(error, path, "null output argument or no channel named");
    return readChecked(path, error, [&](Imf::InputFile& file, const Imath::Box2i& dw, int64_t w, int64_t h) {
        const Imf::ChannelList& list = file.header().channels();
        for (const std::string& n : names)
            if (!list.findChannel(n.c_str())) return fail(error, path, "has no channel '" + n + "'");
        const size_t n = names.size();
        std::vector<float> pixels(size_t(w) * size_t(h) * n, 0.f);
        Imf::FrameBuffer frame;
        for (size_t c = 0; c < n; ++c)
            frame.insert(names[c].c_str(),
                         Imf::Slice::Make(Imf::FLOAT, pixels.data() + c, dw, n * sizeof(float), size_t(w) * n * sizeof(float)));
        file.setFrameBuffer(frame);
        file.readPixels(dw.min.y, dw.max.y);
        *width = uint32_t(w);
        *height = uint32_t(h);
        *data = std::move(pixels);
        return Result::Success;
    });
}

}  // namespace canopy::exr
