// Specialisation before the driver sees a shader: the SPIR-V's specialisation constants are frozen to
// the pipeline's values and the branches they decide are removed, with the functions only those
// branches called. Drivers inline every call before they fold the constants (Mesa's NIR does), so a
// shader whose dead branches call large functions costs them all at compile time: the sample
// renderer's main pass spent ~4 s a pipeline on lavapipe inlining the seven lights a one-light scene
// does not have. One SPIR-V still serves every variant; the choice is made per pipeline, as
// specialisation constants promise.
#pragma once

#include <volk.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace canopy::host {

// `code` (bytes long) with each constant of `info` (SpecId = constantID, 32-bit values) frozen and the
// branches it decides removed. Empty when the optimiser refuses the module; the caller then keeps the
// original with its VkSpecializationInfo, which gives the same pipeline more slowly.
std::vector<uint32_t> specializeSpirv(const uint32_t* code, size_t bytes, const VkSpecializationInfo& info);

}  // namespace canopy::host
