#include "spirv_specialize.h"

#include <spirv-tools/optimizer.hpp>

#include <cstring>
#include <string>
#include <unordered_map>

namespace canopy::host {

std::vector<uint32_t> specializeSpirv(const uint32_t* code, size_t bytes, const VkSpecializationInfo& info) {
    std::unordered_map<uint32_t, std::string> values;
    for (uint32_t i = 0; i < info.mapEntryCount; ++i) {
        const VkSpecializationMapEntry& entry = info.pMapEntries[i];
        // Only 32-bit integer constants are written here; anything else is left to the driver.
        if (entry.size != sizeof(int32_t) || entry.offset + entry.size > info.dataSize) return {};
        int32_t value = 0;
        std::memcpy(&value, static_cast<const char*>(info.pData) + entry.offset, sizeof value);
        values[entry.constantID] = std::to_string(value);
    }
    spvtools::Optimizer optimizer(SPV_ENV_VULKAN_1_3);
    optimizer.SetMessageConsumer([](spv_message_level_t, const char*, const spv_position_t&, const char*) {});
    optimizer.RegisterPass(spvtools::CreateSetSpecConstantDefaultValuePass(values))
        .RegisterPass(spvtools::CreateFreezeSpecConstantValuePass())
        .RegisterPass(spvtools::CreateFoldSpecConstantOpAndCompositePass())
        .RegisterPass(spvtools::CreateDeadBranchElimPass())
        .RegisterPass(spvtools::CreateEliminateDeadFunctionsPass());
    // The embedded SPIR-V was validated when it was built (glslangValidator --spirv-val); validating it
    // again here would cost more than the passes.
    spvtools::OptimizerOptions options;
    options.set_run_validator(false);
    std::vector<uint32_t> out;
    if (!optimizer.Run(code, bytes / sizeof(uint32_t), &out, options)) return {};
    return out;
}

}  // namespace canopy::host
