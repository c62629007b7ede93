// canopy::exr — OpenEXR I/O for light maps, baked terms and test images. No exception escapes.
#pragma once

#include <canopy/canopy.h>

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::exr {

inline constexpr uint32_t kMaxChannels = 64;

// Writes a scan-line EXR with `channels` FLOAT channels (1..4 unnamed, 1..kMaxChannels named),
// losslessly compressed. `data` is interleaved, `channels` floats per pixel, row-major, top row first.
// `channelNames` gives one name per channel (e.g. the AOVs' "P.X", "class", "V"); null = "R", "G", "B", "A". The file is written to a
// temporary name next to `path` and renamed, so a failure leaves no partial file.
// Errors (InvalidArgument) set `*error` to "<path>: <problem>".
Result writeExr(const std::string& path, uint32_t width, uint32_t height, uint32_t channels, const float* data,
                const char* const* channelNames, std::string* error);

// Reads an EXR into 4 floats per pixel (RGBA, top row first). Channels found by name: R/G/B/A, or
// Y (luminance) for grey images; a missing G or B repeats R (or Y), a missing A is 1. A file with
// none of R/Y maps its first channels (in the file's alphabetical order) to R, G, B, A.
// Missing, directory, non-EXR or truncated input -> InvalidArgument with "<path>: <problem>".
Result readExr(const std::string& path, uint32_t* width, uint32_t* height, std::vector<float>* rgba, std::string* error);

// Reads the channels named in `names` (any count, e.g. an AOV file's "P.X" .. "V") into `data`,
// interleaved in the order given, top row first. A channel the file lacks is an InvalidArgument
// naming it; the same checks of the file as readExr.
Result readExrChannels(const std::string& path, const std::vector<std::string>& names, uint32_t* width, uint32_t* height,
                       std::vector<float>* data, std::string* error);

}  // namespace canopy::exr
