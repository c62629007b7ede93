// Readers look before they allocate (issue 26): a file whose header declares a huge image is
// refused by its sizes before the library allocates for pixels. Each read runs in a forked child
// under a low address-space limit (RLIMIT_AS), where an allocation the reader should not have
// tried fails (std::bad_alloc, stb's "outofmem") instead of being hidden by overcommit; the test
// expects the refusal that names the size.
#include <canopy/exr.h>

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "exr_header_builder.h"
#include "image_io.h"
#include "test_host.h"

// AddressSanitizer reserves terabytes of shadow address space: no address-space limit can work there.
#if defined(__SANITIZE_ADDRESS__)
#define CANOPY_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CANOPY_TEST_ASAN 1
#endif
#endif

using namespace canopy;
namespace fs = std::filesystem;

namespace {

// The process's mapped address space now (VmSize), so the limit leaves the same headroom however
// large the test binary and its libraries are.
uint64_t addressSpaceBytes() {
    std::ifstream status("/proc/self/status");
    std::string key;
    uint64_t kib = 0;
    while (status >> key)
        if (key == "VmSize:" && (status >> kib)) return kib * 1024;
    return 0;
}

constexpr uint64_t kHeadroomBytes = uint64_t(768) << 20;  // far less than the 2 GiB and more the hostile files ask for

// Runs `read` in a child whose address space may grow by kHeadroomBytes only; returns what `read`
// returned (its message), or what became of the child.
std::string readUnderAddressLimit(const std::function<std::string()>& read) {
    int fds[2];
    if (::pipe(fds) != 0) return "pipe failed";
    const uint64_t limit = addressSpaceBytes() + kHeadroomBytes;
    const pid_t pid = ::fork();
    if (pid < 0) return "fork failed";
    if (pid == 0) {
        ::close(fds[0]);
        const rlimit r{rlim_t(limit), rlim_t(limit)};
        std::string message = ::setrlimit(RLIMIT_AS, &r) == 0 ? "" : "setrlimit failed";
        if (message.empty()) {
            try {
                message = read();
            } catch (const std::exception& e) {
                message = std::string("exception: ") + e.what();
            }
        }
        const ssize_t written = ::write(fds[1], message.data(), message.size());
        ::_exit(written == ssize_t(message.size()) ? 0 : 1);
    }
    ::close(fds[1]);
    std::string message;
    char chunk[512];
    for (ssize_t n; (n = ::read(fds[0], chunk, sizeof chunk)) > 0;) message.append(chunk, size_t(n));
    ::close(fds[0]);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (WIFSIGNALED(status)) return message + " [child killed by signal " + std::to_string(WTERMSIG(status)) + "]";
    return message;
}

std::string readExrMessage(const fs::path& path) {
    uint32_t w = 0, h = 0;
    std::vector<float> rgba;
    std::string error;
    const Result r = exr::readExr(path.string(), &w, &h, &rgba, &error);
    return r == Result::Success ? "read " + std::to_string(w) + "x" + std::to_string(h) : error;
}

std::string readPngMessage(const fs::path& path) {
    uint32_t w = 0, h = 0;
    std::vector<uint8_t> rgba;
    std::string error;
    return image::readPng(path.string(), &w, &h, &rgba, &error) ? "read " + std::to_string(w) + "x" + std::to_string(h) : error;
}

void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// Big-endian 32-bit, as PNG stores its numbers.
void appendBe32(std::vector<uint8_t>* out, uint32_t v) {
    for (int k = 3; k >= 0; --k) out->push_back(uint8_t(v >> (8 * k)));
}

// A PNG (signature, IHDR, one IDAT, IEND) whose header declares width x height grey pixels and
// whose single stored zlib block holds one row of a 1-pixel-wide image. The CRCs are zero (stb does not check them).
std::vector<uint8_t> pngDeclaring(uint32_t width, uint32_t height) {
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const auto chunk = [&](const char* type, const std::vector<uint8_t>& data) {
        appendBe32(&png, uint32_t(data.size()));
        png.insert(png.end(), type, type + 4);
        png.insert(png.end(), data.begin(), data.end());
        appendBe32(&png, 0);
    };
    std::vector<uint8_t> ihdr;
    appendBe32(&ihdr, width);
    appendBe32(&ihdr, height);
    ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // 8-bit grey, deflate, no filter, no interlace
    chunk("IHDR", ihdr);
    // zlib: header, one final stored block of the first row (filter byte + 1 grey byte, whole for
    // width 1), and the Adler-32 of those zeros (a = 1, b = their count).
    constexpr uint8_t kRowBytes = 2;
    std::vector<uint8_t> idat = {0x78, 0x01, 0x01, kRowBytes, 0x00, uint8_t(~kRowBytes), 0xff};
    idat.insert(idat.end(), kRowBytes, 0);
    appendBe32(&idat, (uint32_t(kRowBytes) << 16) | 1u);
    chunk("IDAT", idat);
    chunk("IEND", {});
    return png;
}

// Reads `path` under the limit and expects "<path>: <refusal>", never a bad_alloc.
void expectExrRefusedUnderLimit(const fs::path& path, const std::string& refusal) {
    const std::string message = readUnderAddressLimit([&] { return readExrMessage(path); });
    EXPECT_NE(message.find(path.string() + ": " + refusal), std::string::npos) << message;
    EXPECT_EQ(message.find("bad_alloc"), std::string::npos) << message;
}

class ReaderLimits : public ::testing::Test {
protected:
    void SetUp() override {
#ifdef CANOPY_TEST_ASAN
        GTEST_SKIP() << "built with AddressSanitizer, whose shadow memory no address-space limit leaves room for";
#endif
    }
};

}  // namespace

// The control: a real file of a few MiB reads under the same limit, so a refusal below is the
// reader's and not the limit's.
TEST_F(ReaderLimits, AValidExrReadsUnderTheLimit) {
    const fs::path path = test::processTempDir() / "valid.exr";
    const std::vector<float> rgba(size_t(512) * 512 * 4, 0.25f);
    std::string error;
    ASSERT_EQ(exr::writeExr(path.string(), 512, 512, 4, rgba.data(), nullptr, &error), Result::Success) << error;
    EXPECT_EQ(readUnderAddressLimit([&] { return readExrMessage(path); }), "read 512x512");
}

// The fuzzer's find: 287 bytes whose channel list runs past its declared size, so that OpenEXR
// reads a data window of 16746497 x 1 from what a size-by-size walk takes for padding; OpenEXR's
// InputFile constructor then allocated 2.1 GB of line buffers.
TEST_F(ReaderLimits, ExrDataWindowIsRefusedNotBadAlloc) {
    const char* source = std::getenv("CANOPY_SOURCE_DIR");
    ASSERT_NE(source, nullptr);
    const fs::path path = fs::path(source) / "ctest/fuzz/regressions/exr/fuzz-exr-oom-2GiB-header.exr";
    ASSERT_TRUE(fs::exists(path)) << path;
    expectExrRefusedUnderLimit(path, "unsupported data window 16746497x1");
}

// A data window within the limits (2^20 x 64 = 2^26 pixels) whose one FLOAT channel under DWAB
// (256 lines per chunk) makes one chunk 1 GiB: refused by the chunk's size before OpenEXR's
// InputFile allocates that line buffer (under OpenEXR's own 2 GiB cap, so OpenEXR would try). The
// file is 64 KiB, enough for the compression bound of a 256 MiB image.
TEST_F(ReaderLimits, ExrChunkLargerThanTheLimitIsRefused) {
    test::ExrHeaderBuilder header;
    header.floatChannels(1);
    header.standardAttributes(/*DWAB_COMPRESSION*/ 9, 1 << 20, 64);
    const fs::path path = test::processTempDir() / "dwab_wide.exr";
    writeBytes(path, header.finish(64 << 10));
    expectExrRefusedUnderLimit(path, "one chunk of scan lines takes 1073741824 bytes");
}

// A tiled 8192 x 8192 image of 1 x 1 ripmap tiles in 512 KiB: enough for the compression bound
// of its 256 MiB of pixels, but not for the 8-byte offset-table entry each of its 2^26 full-size
// tiles needs. Refused by that count before OpenEXR opens the file (OpenEXR itself would read the
// table until the file ends: "Early end of file").
TEST_F(ReaderLimits, ExrTileCountBeyondTheFileIsRefused) {
    test::ExrHeaderBuilder header;
    header.floatChannels(1);
    header.standardAttributes(/*NO_COMPRESSION*/ 0, 8192, 8192);
    header.tiles(1, 1, /*RIPMAP_LEVELS*/ 2);
    const fs::path path = test::processTempDir() / "ripmap_1x1.exr";
    writeBytes(path, header.finish(512 << 10));
    expectExrRefusedUnderLimit(path, "truncated or corrupt EXR: 524288 bytes cannot hold a 8192x8192 image");
}

// A 30000 x 30000 grey PNG in 70 bytes: stb's own check (at most 2^30 bytes in the file's
// channels) lets it through, then stb allocates 3.6 GB of RGBA8 before it inflates a byte (the
// reader before issue 26 died of SIGSEGV here).
TEST_F(ReaderLimits, PngSizeIsRefusedBeforeDecoding) {
    const fs::path control = test::processTempDir() / "small.png";
    writeBytes(control, pngDeclaring(1, 1));
    EXPECT_EQ(readUnderAddressLimit([&] { return readPngMessage(control); }), "read 1x1");  // the hand-made PNG is a PNG
    const fs::path path = test::processTempDir() / "huge.png";
    writeBytes(path, pngDeclaring(30000, 30000));
    const std::string message = readUnderAddressLimit([&] { return readPngMessage(path); });
    EXPECT_NE(message.find(path.string() + ": PNG declares 30000x30000 pixels"), std::string::npos) << message;
}
