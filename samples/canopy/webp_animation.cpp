#include "webp_animation.h"

#include <canopy/atomic_file.h>

#include <webp/encode.h>
#include <webp/mux.h>

#include <cmath>
#include <cstdio>
#include <memory>

namespace canopy::runner {

namespace {

struct EncoderDeleter {
    void operator()(WebPAnimEncoder* e) const { WebPAnimEncoderDelete(e); }
};

// Adds one frame at `timestampMs`; false when the encoder refused it.
bool addFrame(WebPAnimEncoder* encoder, uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba, int timestampMs,
              const WebPConfig& config) {
    WebPPicture picture;
    if (!WebPPictureInit(&picture)) return false;
    picture.width = int(width);
    picture.height = int(height);
    picture.use_argb = 1;
    bool ok = WebPPictureImportRGBA(&picture, rgba.data(), int(width) * 4) != 0;
    ok = ok && WebPAnimEncoderAdd(encoder, &picture, timestampMs, &config) != 0;
    WebPPictureFree(&picture);
    return ok;
}

}  // namespace

bool writeWebpAnimation(const std::string& path, uint32_t width, uint32_t height, const std::vector<std::vector<uint8_t>>& frames,
                        const WebpOptions& options, std::string* error) {
    if (frames.empty() || width == 0 || height == 0 || width > 16383 || height > 16383 || !(options.fps > 0.f)) {
        *error = path + ": an animated WebP needs frames of 1..16383 pixels a side and fps > 0";
        return false;
    }
    WebPAnimEncoderOptions animOptions;
    WebPConfig config;
    if (!WebPAnimEncoderOptionsInit(&animOptions) || !WebPConfigInit(&config)) {
        *error = path + ": libwebp version mismatch";
        return false;
    }
    animOptions.anim_params.loop_count = 0;  // forever
    config.quality = options.quality;
    config.method = 4;
    const std::unique_ptr<WebPAnimEncoder, EncoderDeleter> encoder(WebPAnimEncoderNew(int(width), int(height), &animOptions));
    if (!encoder) {
        *error = path + ": could not start the WebP encoder";
        return false;
    }
    const double frameMs = 1000.0 / double(options.fps);
    for (size_t f = 0; f < frames.size(); ++f) {
        if (frames[f].size() != size_t(width) * height * 4 ||
            !addFrame(encoder.get(), width, height, frames[f], int(std::lround(double(f) * frameMs)), config)) {
            *error = path + ": the WebP encoder refused frame " + std::to_string(f) + " (" + WebPAnimEncoderGetError(encoder.get()) + ")";
            return false;
        }
    }
    // The final timestamp closes the last frame.
    WebPData data;
    WebPDataInit(&data);
    if (!WebPAnimEncoderAdd(encoder.get(), nullptr, int(std::lround(double(frames.size()) * frameMs)), nullptr) ||
        !WebPAnimEncoderAssemble(encoder.get(), &data)) {
        *error = path + ": the WebP encoder could not assemble the animation";
        WebPDataClear(&data);
        return false;
    }
    const std::string bytes(reinterpret_cast<const char*>(data.bytes), data.size);
    WebPDataClear(&data);
    return files::writeTextAtomically(path, bytes, error);
}

}  // namespace canopy::runner
