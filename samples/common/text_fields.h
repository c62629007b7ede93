// Text helpers of the sample tools: three comma-separated finite numbers from an option value, and
// a JSON string literal. Header-only, so any sample target can use them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace canopy::text {

// "a,b,c" -> out[0..2]: exactly two commas, each part one whole finite number. False otherwise
// (out then unspecified).
inline bool parseTriple(const std::string& text, double out[3]) {
    if (std::count(text.begin(), text.end(), ',') != 2) return false;
    size_t start = 0;
    for (int i = 0; i < 3; ++i) {
        const size_t stop = i < 2 ? text.find(',', start) : text.size();
        const std::string part = text.substr(start, stop - start);
        char* end = nullptr;
        out[i] = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || !std::isfinite(out[i])) return false;
        start = stop + 1;
    }
    return true;
}

// `text` as a JSON string literal: quotes and backslashes escaped, control characters dropped.
inline std::string jsonString(const std::string& text) {
    std::string literal(1, '"');
    literal.reserve(text.size() + 2);
    for (const char c : text) {
        if (static_cast<unsigned char>(c) < 0x20) continue;
        if (c == '"' || c == '\\') literal.push_back('\\');
        literal.push_back(c);
    }
    literal.push_back('"');
    return literal;
}

}  // namespace canopy::text
