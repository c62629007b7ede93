// Built against an installed Canopy: the headers, the macros and the linked library agree.
#include <canopy/canopy.h>
#include <canopy/canopy_layouts.h>

#include <cstdio>
#include <string_view>

int main() {
    const canopy::Version v = canopy::runtimeVersion();
    std::printf("canopy runtimeVersion %u.%u.%u, headers %d.%d.%d\n", v.major, v.minor, v.patch, CANOPY_VERSION_MAJOR,
                CANOPY_VERSION_MINOR, CANOPY_VERSION_PATCH);
    if (v.major != CANOPY_VERSION_MAJOR || v.minor != CANOPY_VERSION_MINOR || v.patch != CANOPY_VERSION_PATCH) {
        std::fprintf(stderr, "version mismatch between the headers and the library\n");
        return 1;
    }
    if (CANOPY_VERSION != CANOPY_MAKE_VERSION(v.major, v.minor, v.patch)) {
        std::fprintf(stderr, "CANOPY_VERSION does not encode the version\n");
        return 1;
    }
    // A call that needs no device: the contract's error names are linked in.
    if (std::string_view(canopy::resultString(canopy::Result::Unsupported)) != "Unsupported") return 1;
    static_assert(canopy::layout::kVertexStride == 32, "installed canopy_layouts.h");
    std::printf("consumer OK\n");
    return 0;
}
