// An animated WebP of RGBA8 frames (`canopy animate`'s preview), through libwebpmux's WebPAnimEncoder
// (Debian libwebp-dev): full colour, frames diffed and compressed by the encoder, shown by browsers and
// by GitHub's README view. Written atomically (canopy::files); false with *error naming the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::runner {

struct WebpOptions {
    float fps = 24.f;
    float quality = 80.f;  // lossy, 0..100
};

// `frames`: width*height*4 bytes each, row 0 = top.
bool writeWebpAnimation(const std::string& path, uint32_t width, uint32_t height, const std::vector<std::vector<uint8_t>>& frames,
                        const WebpOptions& options, std::string* error);

}  // namespace canopy::runner
