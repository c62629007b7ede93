// Hand-written OpenEXR headers for the hostile-input tests, built byte by byte from the file
// layout (magic, version, "name\0type\0" + int32 size + value per attribute, an empty name at the
// end) and independent of the reader under test and of OpenEXR.
#pragma once

#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <vector>

namespace canopy::test {

struct ExrHeaderBuilder {
    std::vector<uint8_t> bytes = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0};  // magic, version 2, single-part scan lines

    static std::vector<uint8_t> i32s(std::initializer_list<int32_t> values) {
        std::vector<uint8_t> out;
        for (int32_t x : values)
            for (int k = 0; k < 4; ++k) out.push_back(uint8_t(uint32_t(x) >> (8 * k)));
        return out;
    }
    void attribute(const char* name, const char* type, const std::vector<uint8_t>& value) {
        bytes.insert(bytes.end(), name, name + std::strlen(name) + 1);
        bytes.insert(bytes.end(), type, type + std::strlen(type) + 1);
        const std::vector<uint8_t> size = i32s({int32_t(value.size())});
        bytes.insert(bytes.end(), size.begin(), size.end());
        bytes.insert(bytes.end(), value.begin(), value.end());
    }
    // `count` FLOAT channels named "A", "B", ... (the channel list is sorted by name, as OpenEXR writes it).
    void floatChannels(int count) {
        std::vector<uint8_t> list;
        for (int c = 0; c < count; ++c) {
            list.push_back(uint8_t('A' + c));
            list.push_back(0);
            // FLOAT, pLinear + reserved, xSampling, ySampling; appended byte by byte (GCC 12 at -O3 reports
            // a false -Warray-bounds inside vector::insert of a range here).
            for (uint8_t byte : i32s({2, 0, 1, 1})) list.push_back(byte);
        }
        list.push_back(0);
        attribute("channels", "chlist", list);
    }
    // The attributes every scan-line file has, for a width x height window at the origin.
    void standardAttributes(int compression, int32_t width, int32_t height) {
        attribute("compression", "compression", {uint8_t(compression)});
        attribute("dataWindow", "box2i", i32s({0, 0, width - 1, height - 1}));
        attribute("displayWindow", "box2i", i32s({0, 0, width - 1, height - 1}));
        attribute("lineOrder", "lineOrder", {0});
        attribute("pixelAspectRatio", "float", i32s({0x3f800000}));
        attribute("screenWindowCenter", "v2f", i32s({0, 0}));
        attribute("screenWindowWidth", "float", i32s({0x3f800000}));
    }
    // Makes the file single-part tiled (version flag 0x200) with tileWidth x tileHeight tiles and
    // `levelMode` 0 (one level), 1 (mipmap) or 2 (ripmap), rounding down.
    void tiles(uint32_t tileWidth, uint32_t tileHeight, uint8_t levelMode) {
        bytes[5] |= 0x02;
        std::vector<uint8_t> description = i32s({int32_t(tileWidth), int32_t(tileHeight)});
        description.push_back(levelMode);
        attribute("tiles", "tiledesc", description);
    }
    // Ends the header and pads the file with zeros (an offset table of "missing" chunks) to `fileBytes`.
    std::vector<uint8_t> finish(size_t fileBytes) {
        bytes.push_back(0);
        if (bytes.size() < fileBytes) bytes.resize(fileBytes, 0);
        return bytes;
    }
};

}  // namespace canopy::test
