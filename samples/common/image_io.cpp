#include "image_io.h"

#include <canopy/atomic_file.h>
#include <canopy/exr.h>


#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>

// stb: implementations compiled here only, with internal linkage (STB_*_STATIC) so they cannot
// clash with another copy linked into the same program (tinygltf carries its own).
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb_image.h>

namespace canopy::image {

namespace {

bool fail(std::string* error, const std::string& message) {
    if (error) *error = message;
    return false;
}

// The largest PNG read: 16384 per side, 2^26 pixels (256 MiB as RGBA8).
constexpr int kMaxPngSide = 16384;
constexpr int64_t kMaxPngPixels = int64_t(1) << 26;

void stbWriteToFile(void* context, void* data, int size) {
    auto* file = static_cast<std::FILE*>(context);
    std::fwrite(data, 1, size_t(size), file);  // a short write sets the error flag, checked after
}

}  // namespace

std::string extensionOf(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

bool writePng(const std::string& path, uint32_t width, uint32_t height, const uint8_t* rgba8, std::string* error) {
    if (width == 0 || height == 0 || !rgba8) return fail(error, path + ": empty image");
    return files::writeAtomically(
        path,
        [&](const std::string& temp, std::string* why) {
            std::FILE* file = std::fopen(temp.c_str(), "wb");
            if (!file) return fail(why, path + ": cannot create file (" + std::strerror(errno) + ")");
            const int ok = stbi_write_png_to_func(stbWriteToFile, file, int(width), int(height), 4, rgba8, int(width * 4));
            const bool writeError = std::ferror(file) != 0;
            const bool closed = std::fclose(file) == 0;
            return ok && !writeError && closed ? true : fail(why, path + ": writing the PNG failed");
        },
        error);
}

bool readPng(const std::string& path, uint32_t* width, uint32_t* height, std::vector<uint8_t>* rgba8,
             std::string* error) {
    int w = 0, h = 0, channels = 0;
    // stb allocates the whole RGBA8 image from the header's size before it inflates a byte, so a
    // few hundred bytes can make it ask for gigabytes: the size is looked at first.
    if (!stbi_info(path.c_str(), &w, &h, &channels)) return fail(error, path + ": cannot read PNG (" + stbi_failure_reason() + ")");
    if (w <= 0 || h <= 0 || w > kMaxPngSide || h > kMaxPngSide || int64_t(w) * h > kMaxPngPixels)
        return fail(error, path + ": PNG declares " + std::to_string(w) + "x" + std::to_string(h) +
                               " pixels (at most 16384 per side and 2^26 in all)");
    stbi_uc* pixels = stbi_load(path.c_str(), &w, &h, &channels, 4);
    if (!pixels) return fail(error, path + ": cannot read PNG (" + stbi_failure_reason() + ")");
    *width = uint32_t(w);
    *height = uint32_t(h);
    rgba8->assign(pixels, pixels + size_t(w) * size_t(h) * 4);
    stbi_image_free(pixels);
    return true;
}

// EXR goes through canopy::exr (one OpenEXR writer/reader for the whole project).
bool writeExr(const std::string& path, uint32_t width, uint32_t height, const float* rgba, std::string* error) {
    if (width == 0 || height == 0 || !rgba) return fail(error, path + ": empty image");
    return canopy::exr::writeExr(path, width, height, 4, rgba, nullptr, error) == canopy::Result::Success;
}

bool readExr(const std::string& path, uint32_t* width, uint32_t* height, std::vector<float>* rgba,
             std::string* error) {
    return canopy::exr::readExr(path, width, height, rgba, error) == canopy::Result::Success;
}

bool writeTextFile(const std::string& path, const std::string& text, std::string* error) {
    return files::writeTextAtomically(path, text, error);
}

}  // namespace canopy::image
