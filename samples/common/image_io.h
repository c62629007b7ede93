// Image files for the samples and the tests: 8-bit PNG (stb) and float RGBA EXR (OpenEXR).
// Writers are atomic (canopy/atomic_file.h): they write a temporary beside <path> and rename it
// over <path>, so a failed run never leaves a half-written image behind. Every function returns
// false with `error` naming the file and the problem; none throws.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::image {

// rgba8: width*height*4 bytes, row 0 = top.
bool writePng(const std::string& path, uint32_t width, uint32_t height, const uint8_t* rgba8, std::string* error);
// Reads any PNG, converted to RGBA8.
bool readPng(const std::string& path, uint32_t* width, uint32_t* height, std::vector<uint8_t>* rgba8,
             std::string* error);

// rgba: width*height*4 floats (linear), row 0 = top; written as 32-bit float R,G,B,A channels.
bool writeExr(const std::string& path, uint32_t width, uint32_t height, const float* rgba, std::string* error);
// Reads R,G,B,A (missing channels: 0 for colour, 1 for alpha) as float.
bool readExr(const std::string& path, uint32_t* width, uint32_t* height, std::vector<float>* rgba,
             std::string* error);

// Writes `text` to `path` atomically (temp + rename).
bool writeTextFile(const std::string& path, const std::string& text, std::string* error);

// Lower-case extension including the dot (".png"), or "".
std::string extensionOf(const std::string& path);

}  // namespace canopy::image
