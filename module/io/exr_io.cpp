// OpenEXR I/O (OpenEXR 3 C++ API). Every OpenEXR exception is caught and turned into a message
// naming the file; input is checked for existence, type and magic before OpenEXR opens it.
#include <canopy/atomic_file.h>
#include <canopy/exr.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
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

// Walks the first header without OpenEXR, because OpenEXR trusts it: Imf::InputFile allocates each
// attribute's declared size (up to 2 GiB for a 60-byte hostile file) and sizes line buffers from
// the dataWindow in its constructor. Layout: magic, version, then attributes "name\0type\0",
// int32 size, data; an empty name ends the header. Returns a problem ("" = fine or left to
// OpenEXR); `width`/`height` get the dataWindow when one was found (else stay 0).
std::string checkHeader(const std::string& path, int64_t* width, int64_t* height) {
    std::error_code ec;
    const uintmax_t fileBytes = fs::file_size(path, ec);
    if (ec) return "";
    constexpr size_t kPeekBytes = 16u << 20;
    const size_t n = size_t(std::min<uintmax_t>(fileBytes, kPeekBytes));
    const bool wholeFile = n == fileBytes;
    std::vector<char> head(n);
    std::ifstream in(path, std::ios::binary);
    if (!in.read(head.data(), std::streamsize(n))) return "";
    size_t at = 8;
    const auto readString = [&](std::string* out) {
        out->clear();
        while (at < n && head[at] != 0 && out->size() < 256) out->push_back(head[at++]);
        if (at >= n || head[at] != 0) return false;
        ++at;
        return true;
    };
    const auto readI32 = [&](size_t pos) {
        uint32_t v = 0;
        for (int k = 3; k >= 0; --k) v = (v << 8) | uint8_t(head[pos + size_t(k)]);
        return int32_t(v);
    };
    std::string name, type;
    while (true) {
        if (!readString(&name)) return wholeFile ? "truncated or corrupt EXR header (an attribute name runs past the end)" : "";
        if (name.empty()) return "";  // end of the header
        if (!readString(&type) || at + 4 > n)
            return wholeFile ? "truncated or corrupt EXR header (attribute '" + name + "' is cut off)" : "";
        const int32_t size = readI32(at);
        at += 4;
        if (size < 0 || at + size_t(size) > n) {
            if (!wholeFile && size >= 0) return "";
            return "corrupt EXR header: attribute '" + name + "' declares " + std::to_string(size) + " bytes, more than the file holds";
        }
        if (name == "dataWindow" && type == "box2i" && size == 16) {
            *width = int64_t(readI32(at + 8)) - readI32(at) + 1;
            *height = int64_t(readI32(at + 12)) - readI32(at + 4) + 1;
        }
        at += size_t(size);
    }
}

bool dataWindowAcceptable(int64_t w, int64_t h) {
    return w > 0 && h > 0 && w <= (1 << 20) && h <= (1 << 20) && w * h <= (int64_t(1) << 26);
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
    int64_t w = 0, h = 0;
    const std::string problem = checkHeader(path, &w, &h);
    if (!problem.empty()) return fail(error, path, problem);
    if ((w != 0 || h != 0) && !dataWindowAcceptable(w, h))
        return fail(error, path, "unsupported data window " + std::to_string(w) + "x" + std::to_string(h) +
                                     " (at most 2^26 pixels, 2^20 per side)");
    return Result::Success;
}

// The opened file's data window, refused when it is too large or cannot fit in the file's bytes.
Result checkOpenedFile(const std::string& path, Imf::InputFile& file, int64_t* width, int64_t* height, std::string* error) {
    if (!file.isComplete()) return fail(error, path, "truncated or incomplete EXR file");
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
    // 2^26 pixels = 1 GiB of RGBA floats; a few header bytes must not make us allocate more.
    if (!dataWindowAcceptable(w, h))
        return fail(error, path, "unsupported data window " + std::to_string(w) + "x" + std::to_string(h) +
                                     " (at most 2^26 pixels, 2^20 per side)");
    // A few hundred header bytes can declare gigabytes of pixels; deflate (ZIP, PIZ, PXR24) cannot
    // compress more than ~1032:1, so a file far smaller than that bound is corrupt, and is refused
    // before the pixel buffer is allocated. DWA (lossy DCT + deflate) gets a looser bound.
    uint64_t channelCount = 0;
    const Imf::ChannelList& list = file.header().channels();
    for (auto it = list.begin(); it != list.end(); ++it) ++channelCount;
    const Imf::Compression c = file.header().compression();
    const uint64_t ratio = (c == Imf::DWAA_COMPRESSION || c == Imf::DWAB_COMPRESSION) ? 65536 : 1032;
    const uint64_t minimumBytes = uint64_t(w) * uint64_t(h) * std::max<uint64_t>(channelCount, 1) * 2 / ratio;
    std::error_code ec;
    const uintmax_t fileBytes = fs::file_size(path, ec);
    if (!ec && fileBytes < minimumBytes)
        return fail(error, path, "truncated or corrupt EXR: " + std::to_string(fileBytes) + " bytes cannot hold a " +
                                     std::to_string(w) + "x" + std::to_string(h) + " image");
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
