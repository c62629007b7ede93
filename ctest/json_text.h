// The runner's JSON files on one line (nlohmann's compact dump: no spaces, keys in the order
// written), so a test can look for a run of keys and values as one substring whatever the
// indentation the writer chose. Empty when the text is not JSON (a search then fails).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace canopy::test {

inline std::string compactJson(const std::string& text) {
    const nlohmann::ordered_json json = nlohmann::ordered_json::parse(text, nullptr, /*allow_exceptions*/ false);
    return json.is_discarded() ? std::string() : json.dump();
}

}  // namespace canopy::test
