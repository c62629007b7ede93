#include "bench_common.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace canopy::bench {

namespace {
int gValidationErrors = 0;

void onCanopyMessage(MessageSeverity severity, const char* message, void*) {
    std::fprintf(stderr, "canopy %s: %s\n", severity == MessageSeverity::Error ? "error" : "info", message);
}
}  // namespace

std::unique_ptr<host::VulkanHost> makeHost(std::string* error) {
    host::HostOptions options;
    const char* validation = std::getenv("CANOPY_VALIDATION");
    options.validation = validation && std::strcmp(validation, "1") == 0;
    // CANOPY_SYNC_VALIDATION=1 (a smoke test's sync twin, as canopy_add_test's): synchronization validation too.
    const char* sync = std::getenv("CANOPY_SYNC_VALIDATION");
    options.synchronizationValidation = options.validation && sync && std::strcmp(sync, "1") == 0;
    options.onValidationMessage = [](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id,
                                     const char* message) {
        if (!(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)) return;
        if (std::strstr(message, "loader_") == message) return;  // the loader's own notice, not an error
        ++gValidationErrors;
        std::fprintf(stderr, "VALIDATION ERROR [%s] %s\n", id, message);
    };
    return host::VulkanHost::create(options, error);
}

int validationErrors() { return gValidationErrors; }

std::unique_ptr<host::VulkanHost> makeHostOrSkip(const std::string& note) {
    std::string error;
    std::unique_ptr<host::VulkanHost> host = makeHost(&error);
    if (host) {
        std::printf("device: %s%s\n", host->deviceDescription().c_str(), note.c_str());
        return host;
    }
    // A device asked for by name that is not there is the caller's mistake, not a machine without
    // Vulkan: fail (exit 3, the devices present named) instead of skipping.
    if (const char* wanted = std::getenv("CANOPY_VK_DEVICE"); wanted && *wanted) {
        std::fprintf(stderr, "error: %s\n", error.c_str());
        std::fflush(stdout);
        std::exit(3);
    }
    std::printf("CANOPY_NO_DEVICE: %s\n", error.c_str());
    return host;
}

int exitStatus(const char* tool, bool ok) {
    if (gValidationErrors > 0) std::fprintf(stderr, "%s: error: %d validation error(s)\n", tool, gValidationErrors);
    return ok && gValidationErrors == 0 ? 0 : 1;
}

ContextPtr makeContext(host::VulkanHost& host) {
    Context* context = nullptr;
    const Result r = createContext(host.contextDesc(onCanopyMessage, nullptr), &context);
    if (r != Result::Success) {
        std::fprintf(stderr, "createContext failed: %s\n", resultString(r));
        return nullptr;
    }
    return ContextPtr(context);
}

Foliage makeTree(uint32_t leafCount) {
    scene::ProceduralTreeParams params;
    if (leafCount > 0) params.leafCount = leafCount;
    params.ground = false;
    Foliage f;
    f.scene = scene::makeProceduralTree(params);
    f.geometry = scene::buildCanopyGeometry(f.scene, /*includeOccluders*/ false);
    f.leafCount = f.geometry.leafCount;
    f.triangleCount = uint32_t(f.geometry.indices.size() / 3);
    return f;
}

std::vector<PackedVertex> packVertices(const scene::CanopyGeometry& g) {
    const size_t count = g.leafIds.size();
    std::vector<PackedVertex> out(count);
    for (size_t v = 0; v < count; ++v) {
        PackedVertex& p = out[v];
        std::memcpy(p.position, &g.positions[3 * v], sizeof p.position);
        p.texcoord[0] = g.texcoords.size() > 2 * v ? g.texcoords[2 * v] : 0.f;
        p.texcoord[1] = g.texcoords.size() > 2 * v ? g.texcoords[2 * v + 1] : 0.f;
        p.leafId = g.leafIds[v];
        p.maskLayer = g.maskLayers.size() > v ? g.maskLayers[v] : kNoMask;
        const float transparency =
            p.leafId > 0 && p.leafId <= g.leafTransparency.size() ? g.leafTransparency[p.leafId - 1] : 0.f;
        p.opacity = 1.f - transparency;
    }
    return out;
}

std::vector<glm::dvec3> groundGrid(const std::vector<float>& positions, const glm::dvec3& light) {
    std::vector<glm::dvec3> out;
    if (!(std::abs(light.y) > 1e-6) || positions.empty()) return out;
    glm::dvec2 lo(INFINITY), hi(-INFINITY);
    for (size_t v = 0; v + 2 < positions.size(); v += 3) {
        const glm::dvec3 p(positions[v], positions[v + 1], positions[v + 2]);
        const glm::dvec3 q = p - light * (p.y / light.y);  // along the light down to y = 0
        lo = glm::min(lo, glm::dvec2(q.x, q.z));
        hi = glm::max(hi, glm::dvec2(q.x, q.z));
    }
    for (uint32_t j = 0; j < kGroundGrid; ++j)
        for (uint32_t i = 0; i < kGroundGrid; ++i)
            out.push_back({lo.x + (hi.x - lo.x) * (i + 0.5) / kGroundGrid, 0.0, lo.y + (hi.y - lo.y) * (j + 0.5) / kGroundGrid});
    return out;
}

double median(std::vector<double> values) { return percentile(std::move(values), 0.5); }

double medianOfPairedRatios(const std::vector<double>& numerator, const std::vector<double>& denominator) {
    return pairedRatios(numerator, denominator).median;
}

PairedRatios pairedRatios(const std::vector<double>& numerator, const std::vector<double>& denominator) {
    std::vector<double> ratios;
    for (size_t i = 0; i < std::min(numerator.size(), denominator.size()); ++i)
        if (numerator[i] > 0.0 && denominator[i] > 0.0) ratios.push_back(numerator[i] / denominator[i]);
    PairedRatios r;
    if (ratios.empty()) return r;
    const auto [lo, hi] = std::minmax_element(ratios.begin(), ratios.end());
    r.min = *lo;
    r.max = *hi;
    r.pairs = ratios.size();
    r.median = median(std::move(ratios));
    return r;
}

std::string pairedText(const PairedRatios& r) {
    char b[128];
    std::snprintf(b, sizeof b, "%.3f (%.3f-%.3f, %zu pairs)", r.median, r.min, r.max, r.pairs);
    return b;
}

std::string pairedFields(const char* key, const PairedRatios& r) {
    char b[256];
    std::snprintf(b, sizeof b, "%s=%.3f %s_min=%.3f %s_max=%.3f %s_pairs=%zu", key, r.median, key, r.min, key, r.max, key, r.pairs);
    return b;
}

double percentile(std::vector<double> values, double p) {
    if (values.empty()) return 0.0;
    std::sort(values.begin(), values.end());
    const double rank = std::ceil(std::clamp(p, 0.0, 1.0) * double(values.size()));
    const size_t index = size_t(std::max(rank, 1.0)) - 1;
    return values[std::min(index, values.size() - 1)];
}

ErrorStats errorStats(const std::vector<double>& absErrors) {
    ErrorStats s;
    if (absErrors.empty()) return s;
    for (double e : absErrors) {
        s.mae += e;
        s.rms += e * e;
    }
    s.mae /= double(absErrors.size());
    s.rms = std::sqrt(s.rms / double(absErrors.size()));
    s.p95 = percentile(absErrors, 0.95);
    return s;
}

bool ArgCursor::next() {
    if (++index_ >= argc_) return false;
    arg_ = argv_[index_];
    if (arg_ == "--help" || arg_ == "-h") {
        std::fputs(usage_, stdout);
        std::exit(0);
    }
    return true;
}

bool ArgCursor::value(std::string* out) {
    if (index_ + 1 >= argc_) {
        std::fprintf(stderr, "error: %s needs a value\n", arg_.c_str());
        return false;
    }
    *out = argv_[++index_];
    return true;
}

bool parseUint(const std::string& text, const char* what, uint32_t* out) {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno != 0 || v > 0xFFFFFFFFull || text[0] == '-') {
        std::fprintf(stderr, "error: %s: '%s' is not a non-negative integer\n", what, text.c_str());
        return false;
    }
    *out = uint32_t(v);
    return true;
}

bool parseFloat(const std::string& text, const char* what, float lo, float hi, float* out) {
    char* end = nullptr;
    const float v = std::strtof(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(v >= lo && v <= hi)) {
        std::fprintf(stderr, "error: %s: '%s' is not a number in [%g, %g]\n", what, text.c_str(), double(lo), double(hi));
        return false;
    }
    *out = v;
    return true;
}

}  // namespace canopy::bench
