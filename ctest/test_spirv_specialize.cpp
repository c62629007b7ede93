// host::specializeSpirv (samples/common/spirv_specialize.h): the constants frozen to the pipeline's
// values, the branches they decide removed with the functions only those called, and a refusal
// (empty) for what it does not handle. That the renderer's frames do not change with it is what
// every image test checks (they render through it).
#include "spirv_specialize.h"
#include "specialize_probe_frag.h"

#include <gtest/gtest.h>

#include <cstring>

namespace {

constexpr uint32_t kOpFunction = 54, kOpFunctionCall = 57, kOpDecorate = 71, kDecorationSpecId = 1;

struct Counts {
    int functions = 0, calls = 0, specIds = 0;
};

Counts count(const std::vector<uint32_t>& words) {
    Counts c;
    for (size_t i = 5; i < words.size();) {  // after the 5-word header
        const uint32_t opcode = words[i] & 0xffffu, length = words[i] >> 16;
        if (length == 0) break;
        c.functions += opcode == kOpFunction;
        c.calls += opcode == kOpFunctionCall;
        c.specIds += opcode == kOpDecorate && length >= 3 && words[i + 2] == kDecorationSpecId;
        i += length;
    }
    return c;
}

std::vector<uint32_t> specialize(const std::vector<int32_t>& values, uint32_t entrySize = sizeof(int32_t)) {
    std::vector<VkSpecializationMapEntry> entries;
    for (uint32_t i = 0; i < values.size(); ++i) entries.push_back({i, uint32_t(i * sizeof(int32_t)), entrySize});
    const VkSpecializationInfo info{uint32_t(entries.size()), entries.data(), values.size() * sizeof(int32_t), values.data()};
    return canopy::host::specializeSpirv(specialize_probe_frag, sizeof specialize_probe_frag, info);
}

TEST(SpirvSpecialize, DeadBranchesLoseTheirCallsAndFunctions) {
    const std::vector<uint32_t> original(specialize_probe_frag, specialize_probe_frag + sizeof specialize_probe_frag / 4);
    const Counts before = count(original);
    EXPECT_EQ(before.calls, 4);
    EXPECT_EQ(before.functions, 5);  // main and the four
    EXPECT_EQ(before.specIds, 2);
    for (int32_t n = 0; n <= 4; ++n) {
        const std::vector<uint32_t> out = specialize({n, 3});
        ASSERT_FALSE(out.empty()) << n;
        const Counts after = count(out);
        EXPECT_EQ(after.calls, n) << "kCount = " << n;
        EXPECT_EQ(after.functions, 1 + n) << "kCount = " << n;
        EXPECT_EQ(after.specIds, 0) << "every constant frozen, kCount = " << n;
    }
}

TEST(SpirvSpecialize, ConstantsLeftOutKeepTheirDefaults) {
    // Only kScale given: kCount keeps its default of 4, so every branch stays.
    const int32_t scale = 2;
    const VkSpecializationMapEntry entry{1, 0, sizeof(int32_t)};
    const VkSpecializationInfo info{1, &entry, sizeof scale, &scale};
    const std::vector<uint32_t> out = canopy::host::specializeSpirv(specialize_probe_frag, sizeof specialize_probe_frag, info);
    ASSERT_FALSE(out.empty());
    EXPECT_EQ(count(out).calls, 4);
}

TEST(SpirvSpecialize, RefusesWhatItDoesNotWrite) {
    // A 64-bit entry, and an entry past the data: empty, so the caller keeps the driver's specialisation.
    EXPECT_TRUE(specialize({1, 1}, sizeof(int64_t)).empty());
    const VkSpecializationMapEntry entry{0, 4, sizeof(int32_t)};
    const int32_t value = 1;
    const VkSpecializationInfo info{1, &entry, sizeof value, &value};
    EXPECT_TRUE(canopy::host::specializeSpirv(specialize_probe_frag, sizeof specialize_probe_frag, info).empty());
    // Not SPIR-V at all.
    const uint32_t garbage[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    const VkSpecializationInfo none{0, nullptr, 0, nullptr};
    EXPECT_TRUE(canopy::host::specializeSpirv(garbage, sizeof garbage, none).empty());
}

}  // namespace
