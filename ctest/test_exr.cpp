// canopy::exr: exact FLOAT round trips for 1..4 channels, channel fallbacks, and bad input.
#include <canopy/exr.h>

#include <gtest/gtest.h>

#include "test_host.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace canopy;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() { return canopy::test::processTempDir(); }

// Values that need all 32 bits: a half or lossy codec would change them.
std::vector<float> pattern(uint32_t w, uint32_t h, uint32_t c) {
    std::vector<float> v(size_t(w) * h * c);
    for (size_t i = 0; i < v.size(); ++i) v[i] = float(i) * 0.0001234567f + (i % 7 == 0 ? 1e6f : 0.f) - (i % 5 == 0 ? 3.25f : 0.f);
    return v;
}

void expectError(const fs::path& path, const char* what) {
    uint32_t w = 0, h = 0;
    std::vector<float> px;
    std::string error;
    EXPECT_EQ(exr::readExr(path.string(), &w, &h, &px, &error), Result::InvalidArgument) << what;
    EXPECT_NE(error.find(path.string()), std::string::npos) << what << ": " << error;
    std::printf("  [%s] %s\n", what, error.c_str());
}

}  // namespace

TEST(Exr, RoundTripExactForEveryChannelCount) {
    const uint32_t w = 37, h = 19;  // odd sizes catch stride mistakes
    for (uint32_t c = 1; c <= 4; ++c) {
        const std::vector<float> data = pattern(w, h, c);
        const fs::path path = tempDir() / ("rt" + std::to_string(c) + ".exr");
        std::string error;
        ASSERT_EQ(exr::writeExr(path.string(), w, h, c, data.data(), nullptr, &error), Result::Success) << error;
        uint32_t rw = 0, rh = 0;
        std::vector<float> px;
        ASSERT_EQ(exr::readExr(path.string(), &rw, &rh, &px, &error), Result::Success) << error;
        ASSERT_EQ(rw, w);
        ASSERT_EQ(rh, h);
        ASSERT_EQ(px.size(), size_t(w) * h * 4);
        for (size_t p = 0; p < size_t(w) * h; ++p) {
            for (uint32_t k = 0; k < 4; ++k) {
                float expected;
                if (k < c) expected = data[p * c + k];
                else if (k == 3) expected = 1.f;  // no A: opaque
                else expected = data[p * c + 0];  // only R: G = B = R
                if (c == 2 && k == 2) expected = data[p * c + 0];  // R, G given: B = R
                ASSERT_EQ(px[p * 4 + k], expected) << "c=" << c << " pixel " << p << " channel " << k;
            }
        }
    }
}

TEST(Exr, TopRowFirstAndNamedChannels) {
    // 1x2: row 0 = 1, row 1 = 2, written as a luminance-only image named Y.
    const float data[2] = {1.f, 2.f};
    const char* names[1] = {"Y"};
    const fs::path path = tempDir() / "y.exr";
    std::string error;
    ASSERT_EQ(exr::writeExr(path.string(), 1, 2, 1, data, names, &error), Result::Success) << error;
    uint32_t w, h;
    std::vector<float> px;
    ASSERT_EQ(exr::readExr(path.string(), &w, &h, &px, &error), Result::Success) << error;
    EXPECT_EQ(px, (std::vector<float>{1, 1, 1, 1, 2, 2, 2, 1}));

    // Custom names (no R/Y): mapped in the file's (alphabetical) order.
    const float two[4] = {5.f, 6.f, 7.f, 8.f};
    const char* custom[2] = {"front", "back"};
    ASSERT_EQ(exr::writeExr(path.string(), 2, 1, 2, two, custom, &error), Result::Success) << error;
    ASSERT_EQ(exr::readExr(path.string(), &w, &h, &px, &error), Result::Success) << error;
    EXPECT_EQ(px, (std::vector<float>{6, 5, 6, 1, 8, 7, 8, 1}));  // back, front, back(=R), A=1
}

TEST(Exr, WriteRejectsBadArgumentsAndLeavesNoFile) {
    const float d[4] = {};
    std::string error;
    const fs::path p = tempDir() / "bad.exr";
    EXPECT_EQ(exr::writeExr(p.string(), 0, 1, 1, d, nullptr, &error), Result::InvalidArgument);
    EXPECT_NE(error.find(p.string()), std::string::npos);
    EXPECT_EQ(exr::writeExr(p.string(), 1, 1, 5, d, nullptr, &error), Result::InvalidArgument);
    EXPECT_EQ(exr::writeExr(p.string(), 1, 1, 1, nullptr, nullptr, &error), Result::InvalidArgument);
    const char* dup[2] = {"R", "R"};
    EXPECT_EQ(exr::writeExr(p.string(), 1, 1, 2, d, dup, &error), Result::InvalidArgument);
    EXPECT_FALSE(fs::exists(p));
    const fs::path noDir = tempDir() / "missing_dir" / "x.exr";
    EXPECT_EQ(exr::writeExr(noDir.string(), 1, 1, 1, d, nullptr, &error), Result::InvalidArgument);
    EXPECT_NE(error.find(noDir.string()), std::string::npos) << error;
    EXPECT_FALSE(fs::exists(noDir));
    EXPECT_EQ(exr::writeExr(tempDir().string(), 1, 1, 1, d, nullptr, &error), Result::InvalidArgument);
    for (const auto& e : fs::directory_iterator(tempDir())) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
}

TEST(Exr, ReadRejectsBadInput) {
    expectError(tempDir() / "nope.exr", "missing");
    fs::create_directories(tempDir() / "dir.exr");
    expectError(tempDir() / "dir.exr", "directory");
    {
        std::ofstream(tempDir() / "empty.exr");
    }
    expectError(tempDir() / "empty.exr", "empty");
    {
        std::ofstream(tempDir() / "text.exr") << "P3 not an exr file at all";
    }
    expectError(tempDir() / "text.exr", "not EXR");
    // A real file cut short at several points: header, offset table, pixel data.
    const std::vector<float> data = pattern(64, 64, 4);
    const fs::path good = tempDir() / "good.exr";
    std::string error;
    ASSERT_EQ(exr::writeExr(good.string(), 64, 64, 4, data.data(), nullptr, &error), Result::Success) << error;
    std::vector<char> bytes;
    {
        std::ifstream in(good, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    for (size_t keep : {size_t(8), size_t(60), bytes.size() / 2, bytes.size() - 10}) {
        const fs::path cut = tempDir() / ("cut" + std::to_string(keep) + ".exr");
        std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(keep));
        expectError(cut, "truncated");
    }
    uint32_t w, h;
    EXPECT_EQ(exr::readExr(good.string(), &w, &h, nullptr, &error), Result::InvalidArgument);
}
