#include "fuzz_entry.h"

#include <canopy/exr.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <vector>

namespace canopy::fuzz {

namespace {
// One file per process, in RAM when /dev/shm exists (the target runs millions of times).
std::string scratchPath() {
    static const std::string path = [] {
        std::error_code ec;
        const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                                                       : std::filesystem::temp_directory_path();
        return (dir / ("canopy_fuzz_exr_" + std::to_string(::getpid()) + ".exr")).string();
    }();
    return path;
}
}  // namespace

bool fuzzExr(const uint8_t* data, size_t size, std::string* whyBroken, bool* loaded) {
    const std::string path = scratchPath();
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
        if (!out) {
            *whyBroken = "cannot write the scratch file " + path;
            return false;
        }
    }
    uint32_t width = 0, height = 0;
    std::vector<float> rgba;
    std::string error;
    const Result r = exr::readExr(path, &width, &height, &rgba, &error);
    std::remove(path.c_str());
    if (loaded) *loaded = r == Result::Success;
    if (r != Result::Success) {
        if (error.rfind(path + ": ", 0) != 0 || error.size() <= path.size() + 2) {
            *whyBroken = "failure message does not name the file: '" + error + "'";
            return false;
        }
        return true;
    }
    if (width == 0 || height == 0 || rgba.size() != size_t(width) * height * 4) {
        *whyBroken = "successful read with inconsistent size";
        return false;
    }
    return true;
}

}  // namespace canopy::fuzz
