// The measurement tools' one command line: CLI11, as the runner's (samples/canopy/main.cpp). Each tool
// builds a CLI::App with the options below and parses with parseCommandLine; a bad value is refused
// with a message naming the option (the smoke tests check that), and the tool exits 2.
#pragma once

#include <canopy/canopy.h>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace canopy::bench {

// A tool's CLI::App. An option given twice takes its last value, as the tools' hand-written parsers
// did (the report and the smoke tests append an override to a tool's usual arguments).
class ToolApp : public CLI::App {
public:
    ToolApp(const std::string& description, const std::string& tool) : CLI::App(description, tool) {
        option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    }
};

// Parses argv into `app`'s options. --help / -h: the help on stdout and exit 0. A bad argument: false,
// after "<tool>: error: <CLI11's message, which starts with the option's name>" on stderr.
bool parseCommandLine(CLI::App& app, int argc, char** argv);

// An unsigned integer or a number in [lo, hi] (NaN refused); the default is shown in --help.
CLI::Option* addUint(CLI::App& app, const std::string& name, uint32_t* out, uint32_t lo, uint32_t hi, const std::string& help);
CLI::Option* addFloat(CLI::App& app, const std::string& name, float* out, float lo, float hi, const std::string& help);
CLI::Option* addNumber(CLI::App& app, const std::string& name, double* out, double lo, double hi, const std::string& help);
// "A,B,C": unsigned integers, each in [lo, hi], at least one.
CLI::Option* addList(CLI::App& app, const std::string& name, std::vector<uint32_t>* out, uint32_t lo, uint32_t hi,
                     const std::string& help);
// "NAME,NAME": names, each one of `allowed`, at least one.
CLI::Option* addNames(CLI::App& app, const std::string& name, std::vector<std::string>* out,
                      const std::vector<std::string>& allowed, const std::string& help);
// "x,y,z": three finite numbers, not all zero (a direction).
CLI::Option* addDirection(CLI::App& app, const std::string& name, float out[3], const std::string& help);
CLI::Option* addDirection(CLI::App& app, const std::string& name, glm::vec3* out, const std::string& help);
// "x,y,z": three finite numbers (a position).
CLI::Option* addPoint(CLI::App& app, const std::string& name, std::optional<glm::vec3>* out, const std::string& help);
// "WxH" (8..largest per side), and a comma list of them.
struct ImageSize {
    uint32_t width, height;
};
CLI::Option* addImageSize(CLI::App& app, const std::string& name, ImageSize* out, const std::string& help,
                          uint32_t largest = 8192);
CLI::Option* addImageSizes(CLI::App& app, const std::string& name, std::vector<ImageSize>* out, const std::string& help,
                           uint32_t largest = 8192);
// One of the names of `choices`, stored as its value; anything else refused naming the option and the choices.
template <class T>
CLI::Option* addChoice(CLI::App& app, const std::string& name, T* out, const std::vector<std::pair<std::string, T>>& choices,
                       const std::string& help) {
    std::string names;
    for (const auto& c : choices) names += (names.empty() ? "" : ", ") + c.first;
    return app.add_option_function<std::string>(
        name,
        [name, out, choices, names](const std::string& text) {
            for (const auto& c : choices)
                if (c.first == text) return void(*out = c.second);
            throw CLI::ValidationError(name, "'" + text + "' is not " + names);
        },
        help + " (" + names + ")");
}
// The tools' names of LightPassDesc::fit (bounds, foliage) and of the light-map encodings (rgba32f,
// rgba16f, unorm16, stencil, stencil16; one, or a comma list).
CLI::Option* addFit(CLI::App& app, const std::string& name, LightMapFit* out, const std::string& help);
CLI::Option* addEncoding(CLI::App& app, const std::string& name, LightMapEncoding* out, const std::string& help);
CLI::Option* addEncodings(CLI::App& app, const std::string& name, std::vector<LightMapEncoding>* out, const std::string& help);
// The name addEncoding takes for `encoding` ("?" for any other value).
const char* encodingName(LightMapEncoding encoding);

}  // namespace canopy::bench
