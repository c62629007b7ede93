#include "bench_cli.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace canopy::bench {

namespace {

std::vector<std::string> splitCommas(const std::string& text) {
    std::vector<std::string> items;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, ',')) items.push_back(item);
    return items;
}

// A whole-string number; false on trailing characters, an empty string, or a non-finite value.
bool wholeNumber(const std::string& text, double* out) {
    char* end = nullptr;
    *out = std::strtod(text.c_str(), &end);
    return !text.empty() && end != text.c_str() && *end == '\0' && std::isfinite(*out);
}

// "0..1", "8..4096": the ranges the tools' messages name.
std::string rangeText(double lo, double hi) {
    char text[64];
    std::snprintf(text, sizeof text, "%g..%g", lo, hi);
    return text;
}

bool wholeUnsigned(const std::string& text, uint64_t* out) {
    if (text.empty() || text[0] < '0' || text[0] > '9') return false;
    char* end = nullptr;
    *out = std::strtoull(text.c_str(), &end, 10);
    return *end == '\0';
}

// Three finite numbers "x,y,z", or a ValidationError naming `name`.
glm::vec3 parseTriple(const std::string& name, const std::string& text) {
    const std::vector<std::string> items = splitCommas(text);
    glm::vec3 v(0.f);
    double d = 0;
    for (size_t i = 0; i < items.size() && items.size() == 3; ++i) {
        if (!wholeNumber(items[i], &d)) break;
        v[int(i)] = float(d);
        if (i == 2) return v;
    }
    throw CLI::ValidationError(name, "'" + text + "' is not three finite numbers x,y,z");
}

glm::vec3 parseDirection(const std::string& name, const std::string& text) {
    const glm::vec3 v = parseTriple(name, text);
    if (glm::dot(v, v) < 1e-12f) throw CLI::ValidationError(name, "'" + text + "' must be three numbers x,y,z, not all zero");
    return v;
}

ImageSize parseImageSize(const std::string& name, const std::string& text, uint32_t largest) {
    unsigned w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%ux%u%c", &w, &h, &tail) != 2 || w < 8 || h < 8 || w > largest || h > largest)
        throw CLI::ValidationError(name, "'" + text + "': expected WxH with 8.." + std::to_string(largest) + " per side");
    return {w, h};
}

std::string sizeText(const ImageSize& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

struct EncodingName {
    const char* name;
    LightMapEncoding encoding;
};
constexpr EncodingName kEncodingNames[] = {{"rgba32f", LightMapEncoding::Rgba32f},
                                           {"rgba16f", LightMapEncoding::Rgba16f},
                                           {"unorm16", LightMapEncoding::Rgba16Unorm},
                                           {"stencil", LightMapEncoding::Rg32fStencil},
                                           {"stencil16", LightMapEncoding::Rg16UnormStencil}};

LightMapEncoding parseEncodingName(const std::string& name, const std::string& text) {
    for (const EncodingName& n : kEncodingNames)
        if (text == n.name) return n.encoding;
    throw CLI::ValidationError(name, "'" + text + "' is not rgba32f, rgba16f, unorm16, stencil or stencil16");
}

}  // namespace

const char* encodingName(LightMapEncoding encoding) {
    for (const EncodingName& n : kEncodingNames)
        if (n.encoding == encoding) return n.name;
    return "?";
}

bool parseCommandLine(CLI::App& app, int argc, char** argv) {
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        std::fputs(app.help().c_str(), stdout);
        std::exit(0);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "%s: error: %s (see %s --help)\n", app.get_name().c_str(), e.what(), app.get_name().c_str());
        return false;
    }
    return true;
}

CLI::Option* addUint(CLI::App& app, const std::string& name, uint32_t* out, uint32_t lo, uint32_t hi, const std::string& help) {
    return app.add_option(name, *out, help)->check(CLI::Range(lo, hi))->capture_default_str();
}

namespace {

template <class Number>
CLI::Option* addBoundedNumber(CLI::App& app, const std::string& name, Number* out, double lo, double hi, const std::string& help) {
    // CLI::Range lets NaN through (every comparison with it is false): the whole text is checked here.
    return app
        .add_option_function<std::string>(
            name,
            [name, out, lo, hi](const std::string& text) {
                double v = 0;
                if (!wholeNumber(text, &v) || !(v >= lo && v <= hi))
                    throw CLI::ValidationError(name, "'" + text + "' is not a number in " + rangeText(lo, hi));
                *out = Number(v);
            },
            help)
        ->default_str(CLI::detail::to_string(*out));
}

}  // namespace

CLI::Option* addFloat(CLI::App& app, const std::string& name, float* out, float lo, float hi, const std::string& help) {
    return addBoundedNumber(app, name, out, lo, hi, help);
}

CLI::Option* addNumber(CLI::App& app, const std::string& name, double* out, double lo, double hi, const std::string& help) {
    return addBoundedNumber(app, name, out, lo, hi, help);
}

CLI::Option* addList(CLI::App& app, const std::string& name, std::vector<uint32_t>* out, uint32_t lo, uint32_t hi,
                     const std::string& help) {
    std::string shown;
    for (uint32_t v : *out) shown += (shown.empty() ? "" : ",") + std::to_string(v);
    return app
        .add_option_function<std::string>(
            name,
            [name, out, lo, hi](const std::string& text) {
                out->clear();
                for (const std::string& item : splitCommas(text)) {
                    uint64_t v = 0;
                    if (!wholeUnsigned(item, &v)) throw CLI::ValidationError(name, "'" + item + "' is not a non-negative integer");
                    if (v < lo || v > hi) throw CLI::ValidationError(name, item + " is outside " + rangeText(lo, hi));
                    out->push_back(uint32_t(v));
                }
                if (out->empty()) throw CLI::ValidationError(name, "empty list");
            },
            help)
        ->default_str(shown);
}

CLI::Option* addNames(CLI::App& app, const std::string& name, std::vector<std::string>* out,
                      const std::vector<std::string>& allowed, const std::string& help) {
    std::string choices;
    for (const std::string& a : allowed) choices += (choices.empty() ? "" : ", ") + a;
    return app.add_option_function<std::string>(
        name,
        [name, out, allowed, choices](const std::string& text) {
            out->clear();
            for (const std::string& item : splitCommas(text)) {
                if (std::find(allowed.begin(), allowed.end(), item) == allowed.end())
                    throw CLI::ValidationError(name, "'" + item + "' is not one of " + choices);
                out->push_back(item);
            }
            if (out->empty()) throw CLI::ValidationError(name, "empty list");
        },
        help + " (" + choices + ")");
}

CLI::Option* addDirection(CLI::App& app, const std::string& name, float out[3], const std::string& help) {
    return app.add_option_function<std::string>(
        name,
        [name, out](const std::string& text) {
            const glm::vec3 v = parseDirection(name, text);
            out[0] = v.x, out[1] = v.y, out[2] = v.z;
        },
        help);
}

CLI::Option* addDirection(CLI::App& app, const std::string& name, glm::vec3* out, const std::string& help) {
    return app.add_option_function<std::string>(
        name, [name, out](const std::string& text) { *out = parseDirection(name, text); }, help);
}

CLI::Option* addPoint(CLI::App& app, const std::string& name, std::optional<glm::vec3>* out, const std::string& help) {
    return app.add_option_function<std::string>(
        name, [name, out](const std::string& text) { *out = parseTriple(name, text); }, help);
}

CLI::Option* addImageSize(CLI::App& app, const std::string& name, ImageSize* out, const std::string& help,
                          uint32_t largest) {
    return app.add_option_function<std::string>(
                  name, [name, out, largest](const std::string& text) { *out = parseImageSize(name, text, largest); }, help)
        ->default_str(sizeText(*out));
}

CLI::Option* addImageSizes(CLI::App& app, const std::string& name, std::vector<ImageSize>* out, const std::string& help,
                           uint32_t largest) {
    std::string shown;
    for (const ImageSize& s : *out) shown += (shown.empty() ? "" : ",") + sizeText(s);
    return app
        .add_option_function<std::string>(
            name,
            [name, out, largest](const std::string& text) {
                out->clear();
                for (const std::string& item : splitCommas(text)) out->push_back(parseImageSize(name, item, largest));
                if (out->empty()) throw CLI::ValidationError(name, "empty list");
            },
            help)
        ->default_str(shown);
}

CLI::Option* addFit(CLI::App& app, const std::string& name, LightMapFit* out, const std::string& help) {
    return addChoice<LightMapFit>(app, name, out, {{"bounds", LightMapFit::Bounds}, {"foliage", LightMapFit::Foliage}}, help);
}

CLI::Option* addEncoding(CLI::App& app, const std::string& name, LightMapEncoding* out, const std::string& help) {
    return app.add_option_function<std::string>(
        name, [name, out](const std::string& text) { *out = parseEncodingName(name, text); },
        help + " (rgba32f, rgba16f, unorm16, stencil, stencil16)");
}

CLI::Option* addEncodings(CLI::App& app, const std::string& name, std::vector<LightMapEncoding>* out, const std::string& help) {
    return app.add_option_function<std::string>(
        name,
        [name, out](const std::string& text) {
            out->clear();
            for (const std::string& item : splitCommas(text)) out->push_back(parseEncodingName(name, item));
            if (out->empty()) throw CLI::ValidationError(name, "empty list");
        },
        help + " (comma list of rgba32f, rgba16f, unorm16, stencil, stencil16)");
}

}  // namespace canopy::bench
