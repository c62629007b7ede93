// Replays every committed fuzz input (ctest/fuzz/regressions/<target>/*: inputs that once crashed,
// hung or broke an invariant, each fixed since; and the seed corpus ctest/fuzz/corpus/<target>/*)
// through the same entry points the libFuzzer targets call. Builds with gcc too.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include "fuzz_entry.h"

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> inputsIn(const fs::path& dir) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec))
        if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<uint8_t> bytesOf(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path fuzzDir() { return fs::path(CANOPY_FUZZ_DIR); }

template <typename Entry>
size_t replay(const char* target, Entry entry) {
    size_t n = 0;
    for (const char* kind : {"regressions", "corpus"})
        for (const fs::path& file : inputsIn(fuzzDir() / kind / target)) {
            const std::vector<uint8_t> bytes = bytesOf(file);
            std::string why;
            bool loaded = false;
            EXPECT_TRUE(entry(bytes.data(), bytes.size(), &why, &loaded)) << file << ": " << why;
            // Seeds are valid files: a seed that stops loading means the loader regressed.
            if (std::string(kind) == "corpus") {
                EXPECT_TRUE(loaded) << file << " (seed) no longer loads";
            }
            ++n;
        }
    return n;
}

}  // namespace

TEST(FuzzRegressions, GltfInputsLoadOrFailCleanly) {
    const size_t n = replay("gltf", canopy::fuzz::fuzzGltf);
    EXPECT_GE(n, 4u) << "seed corpus missing under " << fuzzDir();
}

TEST(FuzzRegressions, ExrInputsLoadOrFailCleanly) {
    const size_t n = replay("exr", canopy::fuzz::fuzzExr);
    EXPECT_GE(n, 3u) << "seed corpus missing under " << fuzzDir();
}
