#include "image_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "image_io.h"

namespace canopy::test {

namespace {

std::string envOr(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

std::string goldenDir() { return envOr("CANOPY_GOLDEN_DIR", "ctest/golden"); }
std::string outputDir() {
    const std::string dir = envOr("CANOPY_TEST_OUTPUT_DIR", "test-output");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    return dir;
}
bool updateGoldens() { return envOr("CANOPY_UPDATE_GOLDENS", "0") == "1"; }

template <class T>
::testing::AssertionResult compareGeneric(const std::string& name, uint32_t width, uint32_t height, const T* actual,
                                          const Tolerance& tol, DiffResult* result, bool isFloat) {
    const std::string ext = isFloat ? ".exr" : ".png";
    const std::string goldenPath = goldenDir() + "/" + name + ext;
    auto writeImage = [&](const std::string& path, const T* pixels, std::string* error) {
        if constexpr (std::is_same_v<T, float>)
            return image::writeExr(path, width, height, pixels, error);
        else
            return image::writePng(path, width, height, pixels, error);
    };
    if (updateGoldens()) {
        std::string error;
        if (!writeImage(goldenPath, actual, &error)) return ::testing::AssertionFailure() << error;
        std::fprintf(stderr, "image_diff: wrote golden %s\n", goldenPath.c_str());
        return ::testing::AssertionSuccess();
    }
    if (!std::filesystem::exists(goldenPath)) {
        std::string error;
        const std::string actualPath = outputDir() + "/" + name + "-actual" + ext;
        writeImage(actualPath, actual, &error);
        return ::testing::AssertionFailure() << "golden " << goldenPath << " is missing (the actual image is at "
                                             << actualPath << "). Create it by running this test with "
                                             << "CANOPY_UPDATE_GOLDENS=1, look at it, and commit it.";
    }
    uint32_t gw = 0, gh = 0;
    std::vector<T> golden;
    std::string error;
    bool loaded;
    if constexpr (std::is_same_v<T, float>)
        loaded = image::readExr(goldenPath, &gw, &gh, &golden, &error);
    else
        loaded = image::readPng(goldenPath, &gw, &gh, &golden, &error);
    if (!loaded) return ::testing::AssertionFailure() << error;

    DiffResult diff;
    const size_t pixels = size_t(width) * height;
    std::vector<uint8_t> diffImage(pixels * 4, 0);
    const bool sameSize = gw == width && gh == height;
    if (sameSize) {
        for (size_t p = 0; p < pixels; ++p) {
            double worst = 0.0;
            for (int c = 0; c < 4; ++c) {
                const double d = std::abs(double(actual[p * 4 + c]) - double(golden[p * 4 + c]));
                worst = std::max(worst, std::isfinite(d) ? d : INFINITY);
            }
            diff.maxDiff = std::max(diff.maxDiff, worst);
            const bool failing = !(worst <= tol.maxAbsDiff);
            diff.failingPixels += failing;
            // Diff image: failing pixels red, others grey by their difference (amplified).
            const double scaled = isFloat ? worst * 255.0 * 8.0 : worst * 8.0;
            const uint8_t g = uint8_t(std::min(255.0, std::isfinite(scaled) ? scaled : 255.0));
            diffImage[p * 4 + 0] = failing ? 255 : g;
            diffImage[p * 4 + 1] = failing ? 0 : g;
            diffImage[p * 4 + 2] = failing ? 0 : g;
            diffImage[p * 4 + 3] = 255;
        }
        diff.failingFraction = pixels ? double(diff.failingPixels) / double(pixels) : 0.0;
    }
    if (result) *result = diff;
    const bool pass = sameSize && diff.failingFraction <= tol.maxFailingFraction;
    if (pass) return ::testing::AssertionSuccess();

    const std::string dir = outputDir();
    const std::string actualPath = dir + "/" + name + "-actual" + ext;
    const std::string diffPath = dir + "/" + name + "-diff.png";
    const std::string jsonPath = dir + "/" + name + ".json";
    writeImage(actualPath, actual, &error);
    if (sameSize) image::writePng(diffPath, width, height, diffImage.data(), &error);
    char json[1024];
    // maxDiff can be infinite only through a NaN pixel: print it as null, never as "nan"/"inf".
    char maxText[64];
    if (std::isfinite(diff.maxDiff))
        std::snprintf(maxText, sizeof maxText, "%.9g", diff.maxDiff);
    else
        std::snprintf(maxText, sizeof maxText, "null");
    std::snprintf(json, sizeof json,
                  "{\n  \"name\": \"%s\",\n  \"golden\": \"%s\",\n  \"size\": [%u, %u],\n  \"golden_size\": [%u, %u],\n"
                  "  \"max_abs_diff\": %s,\n  \"failing_pixels\": %llu,\n  \"failing_fraction\": %.9g,\n"
                  "  \"tolerance\": {\"max_abs_diff\": %.9g, \"max_failing_fraction\": %.9g}\n}\n",
                  name.c_str(), goldenPath.c_str(), width, height, gw, gh, maxText,
                  (unsigned long long)diff.failingPixels, diff.failingFraction, tol.maxAbsDiff, tol.maxFailingFraction);
    image::writeTextFile(jsonPath, json, &error);
    auto failure = ::testing::AssertionFailure();
    if (!sameSize)
        failure << name << ": size " << width << "x" << height << " differs from golden " << gw << "x" << gh;
    else
        failure << name << ": " << diff.failingPixels << " pixels (" << diff.failingFraction * 100.0
                << "%) differ by more than " << tol.maxAbsDiff << " (max diff " << maxText << "; allowed "
                << tol.maxFailingFraction * 100.0 << "%)";
    failure << "; see " << actualPath << ", " << diffPath << ", " << jsonPath;
    return failure;
}

}  // namespace

::testing::AssertionResult compareToGolden(const std::string& name, uint32_t width, uint32_t height,
                                           const uint8_t* rgba8, const Tolerance& tolerance, DiffResult* result) {
    return compareGeneric<uint8_t>(name, width, height, rgba8, tolerance, result, false);
}

::testing::AssertionResult compareToGolden(const std::string& name, uint32_t width, uint32_t height,
                                           const float* rgba, const Tolerance& tolerance, DiffResult* result) {
    return compareGeneric<float>(name, width, height, rgba, tolerance, result, true);
}

}  // namespace canopy::test
