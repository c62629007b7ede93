// Allocation-failure injection (issue 6). Host memory: VkAllocationCallbacks that fail the k-th
// allocation (k = 1, 2, ... until creation succeeds) for createContext, createBake and
// createLightPass. Device memory: a vkGetDeviceProcAddr wrapper whose vkAllocateMemory fails the
// k-th call. Every failure must be a Result (OutOfHostMemory / OutOfDeviceMemory), leave the out
// pointer null, and free everything it made: the callbacks and the vkAllocateMemory/vkFreeMemory
// wrappers count live allocations, which must be zero after each failure and after destroy*.
// Leaked Vulkan objects are also reported by the validation layer when the test device is
// destroyed (the test host fails the process on those). The host carries on after each failure.
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/single_tree.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <new>

#include "test_host.h"

using namespace canopy;

namespace {

// ---- host allocation callbacks that count and fail on demand ----
struct FailingAllocator {
    uint64_t calls = 0;        // allocations + reallocations seen since arm()
    uint64_t failAt = 0;       // 0 = never fail; else fail the failAt-th call
    int64_t live = 0;          // allocations not yet freed
    uint64_t failures = 0;     // how many calls were failed
    std::map<void*, size_t> blocks;

    void arm(uint64_t k) {
        calls = 0;
        failAt = k;
        failures = 0;
    }
    bool shouldFail() {
        ++calls;
        if (failAt != 0 && calls == failAt) {
            ++failures;
            return true;
        }
        return false;
    }

    static void* VKAPI_CALL allocate(void* user, size_t size, size_t alignment, VkSystemAllocationScope) {
        auto* self = static_cast<FailingAllocator*>(user);
        if (self->shouldFail()) return nullptr;
        if (alignment < sizeof(void*)) alignment = sizeof(void*);
        void* p = nullptr;
        if (posix_memalign(&p, alignment, size ? size : 1) != 0) return nullptr;
        self->blocks[p] = size;
        ++self->live;
        return p;
    }
    static void* VKAPI_CALL reallocate(void* user, void* original, size_t size, size_t alignment, VkSystemAllocationScope scope) {
        auto* self = static_cast<FailingAllocator*>(user);
        if (!original) return allocate(user, size, alignment, scope);
        if (size == 0) {
            release(user, original);
            return nullptr;
        }
        if (self->shouldFail()) return nullptr;  // the original stays valid, as the spec requires
        if (alignment < sizeof(void*)) alignment = sizeof(void*);
        void* p = nullptr;
        if (posix_memalign(&p, alignment, size) != 0) return nullptr;
        auto it = self->blocks.find(original);
        const size_t old = it != self->blocks.end() ? it->second : 0;
        std::memcpy(p, original, old < size ? old : size);
        if (it != self->blocks.end()) self->blocks.erase(it);
        std::free(original);
        self->blocks[p] = size;
        return p;
    }
    static void VKAPI_CALL release(void* user, void* memory) {
        if (!memory) return;
        auto* self = static_cast<FailingAllocator*>(user);
        auto it = self->blocks.find(memory);
        if (it == self->blocks.end()) {
            ADD_FAILURE() << "pfnFree of a pointer these callbacks never returned";
            return;
        }
        self->blocks.erase(it);
        --self->live;
        std::free(memory);
    }

    VkAllocationCallbacks callbacks() {
        VkAllocationCallbacks cb{};
        cb.pUserData = this;
        cb.pfnAllocation = &allocate;
        cb.pfnReallocation = &reallocate;
        cb.pfnFree = &release;
        return cb;
    }
};

// ---- vkAllocateMemory that fails the k-th call, and counts live device allocations ----
struct DeviceMemoryFaults {
    PFN_vkGetDeviceProcAddr real = nullptr;
    PFN_vkAllocateMemory realAllocate = nullptr;
    PFN_vkFreeMemory realFree = nullptr;
    uint64_t calls = 0, failAt = 0, failures = 0;
    int64_t live = 0;
};
DeviceMemoryFaults gDeviceFaults;

VKAPI_ATTR VkResult VKAPI_CALL failingAllocateMemory(VkDevice device, const VkMemoryAllocateInfo* info, const VkAllocationCallbacks* a,
                                                     VkDeviceMemory* memory) {
    ++gDeviceFaults.calls;
    if (gDeviceFaults.failAt != 0 && gDeviceFaults.calls == gDeviceFaults.failAt) {
        ++gDeviceFaults.failures;
        return VK_ERROR_OUT_OF_DEVICE_MEMORY;
    }
    const VkResult r = gDeviceFaults.realAllocate(device, info, a, memory);
    if (r == VK_SUCCESS) ++gDeviceFaults.live;
    return r;
}
VKAPI_ATTR void VKAPI_CALL countingFreeMemory(VkDevice device, VkDeviceMemory memory, const VkAllocationCallbacks* a) {
    if (memory != VK_NULL_HANDLE) --gDeviceFaults.live;
    gDeviceFaults.realFree(device, memory, a);
}
VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL faultyGetDeviceProcAddr(VkDevice device, const char* name) {
    if (std::strcmp(name, "vkAllocateMemory") == 0) return reinterpret_cast<PFN_vkVoidFunction>(&failingAllocateMemory);
    if (std::strcmp(name, "vkFreeMemory") == 0) return reinterpret_cast<PFN_vkVoidFunction>(&countingFreeMemory);
    return gDeviceFaults.real(device, name);
}

// Small but complete geometry: two leaves (one masked) and an occluder.
struct Geometry {
    std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 3, 0, 0, 2, 1, 0, 0, 0, -1, 3, 0, -1, 0, 3, -1};
    std::vector<float> texcoords = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    std::vector<uint32_t> leafIds = {1, 1, 1, 2, 2, 2, 0, 0, 0};
    std::vector<uint32_t> maskLayers = {kNoMask, kNoMask, kNoMask, 0, 0, 0, kNoMask, kNoMask, kNoMask};
    std::vector<uint32_t> indices = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    std::vector<float> transparency = {0.2f, 0.4f};
    std::vector<uint8_t> mask = std::vector<uint8_t>(8 * 8, 255);
    GeometryDesc desc() const {
        GeometryDesc g;
        g.positions = positions.data();
        g.texcoords = texcoords.data();
        g.leafIds = leafIds.data();
        g.maskLayers = maskLayers.data();
        g.vertexCount = 9;
        g.indices = indices.data();
        g.indexCount = 9;
        g.leafCount = 2;
        g.leafTransparency = transparency.data();
        return g;
    }
    AlphaMaskDesc masks() const { return {mask.data(), 8, 8, 1, 0.5f}; }
};

// Creates with failure k = 1, 2, ... until it succeeds; returns the number of failing ks.
// `create` returns the Result and stores the object; `destroy` frees it; `live` counts what the
// injection layer sees as still allocated.
struct Sweep {
    uint64_t failures = 0;      // ks that failed
    uint64_t succeededAt = 0;   // the k at which creation first succeeded (no injected failure hit)
};

constexpr uint64_t kMaxK = 5000;  // guard: a creation that never stops allocating fails the test

}  // namespace

// This file's own host (not test::testHost()): the driver reports each injected failure through
// the debug messenger as an ERROR naming VK_ERROR_OUT_OF_HOST/DEVICE_MEMORY, which is the expected
// outcome here; every other validation error (leaked objects at vkDestroyDevice included) fails.
namespace {
int gUnexpectedValidationErrors = 0;
std::unique_ptr<host::VulkanHost> gHost;
bool gHostTried = false;

bool isInjectedFailureReport(const char* message) {
    return std::strstr(message, "VK_ERROR_OUT_OF_HOST_MEMORY") || std::strstr(message, "VK_ERROR_OUT_OF_DEVICE_MEMORY");
}

host::VulkanHost* faultHost() {
    if (!gHostTried) {
        gHostTried = true;
        host::HostOptions options;
        options.validation = test::env("CANOPY_VALIDATION", "1") != "0";
        options.synchronizationValidation = test::env("CANOPY_SYNC_VALIDATION", "0") == "1";
        options.onValidationMessage = [](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
            if (!(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)) return;
            if (std::strstr(message, "loader_") == message || isInjectedFailureReport(message)) return;
            ++gUnexpectedValidationErrors;
            ADD_FAILURE() << "validation error [" << id << "] " << message;
        };
        std::string error;
        gHost = host::VulkanHost::create(options, &error);
        if (!gHost) std::fprintf(stderr, "CANOPY_NO_DEVICE: %s\n", error.c_str());
    }
    return gHost.get();
}

class FaultHostEnvironment : public ::testing::Environment {
public:
    void TearDown() override {
        gHost.reset();  // vkDestroyDevice: the layer reports objects Canopy leaked
        if (gUnexpectedValidationErrors > 0) ADD_FAILURE() << gUnexpectedValidationErrors << " validation error(s)";
    }
};
const auto* const kFaultEnvironment = ::testing::AddGlobalTestEnvironment(new FaultHostEnvironment);
}  // namespace

class AllocationFailure : public ::testing::Test {
protected:
    void SetUp() override {
        if (!faultHost()) GTEST_SKIP() << "CANOPY_NO_DEVICE: no Vulkan device";
        allocatorCallbacks = allocator.callbacks();
    }
    ContextDesc desc(bool withAllocator) {
        ContextDesc d = faultHost()->contextDesc(test::recordCanopyMessage, nullptr);
        if (withAllocator) d.allocator = &allocatorCallbacks;
        return d;
    }
    FailingAllocator allocator;
    VkAllocationCallbacks allocatorCallbacks{};
};

TEST_F(AllocationFailure, CreateContextHostMemory) {
    Sweep sweep;
    for (uint64_t k = 1; k <= kMaxK; ++k) {
        SCOPED_TRACE("failing host allocation " + std::to_string(k));
        allocator.arm(k);
        Context* context = reinterpret_cast<Context*>(uintptr_t(1));
        const Result r = createContext(desc(true), &context);
        allocator.failAt = 0;  // disarm, keeping the failure count
        if (allocator.failures == 0) {  // allocation k never happened: creation ran to completion
            ASSERT_EQ(r, Result::Success);
            ASSERT_NE(context, nullptr);
            EXPECT_GT(allocator.live, 0) << "the context's own memory should come from the callbacks";
            destroyContext(context);
            EXPECT_EQ(allocator.live, 0) << "destroyContext leaves host allocations";
            sweep.succeededAt = k;
            break;
        }
        ASSERT_EQ(r, Result::OutOfHostMemory) << resultString(r);
        EXPECT_EQ(context, nullptr);
        ASSERT_EQ(allocator.live, 0) << "failed createContext leaves host allocations";
        ++sweep.failures;
    }
    ASSERT_GT(sweep.succeededAt, 0u) << "createContext never succeeded within " << kMaxK << " allocations";
    std::printf("createContext: %llu failure points, each OutOfHostMemory with nothing leaked\n",
                static_cast<unsigned long long>(sweep.failures));
    EXPECT_GE(sweep.failures, 1u);
}

namespace {

// What a sweep fails: the k-th host allocation through the callbacks (Result::OutOfHostMemory)...
struct HostFaults {
    FailingAllocator& allocator;
    const char* what = "host allocation";
    Result expected = Result::OutOfHostMemory;
    bool creationAllocates = false;  // an object may live in memory the context already holds
    int64_t live() const { return allocator.live; }
    void arm(uint64_t k) { allocator.arm(k); }
    uint64_t disarm() {  // keeps the failure count
        allocator.failAt = 0;
        return allocator.failures;
    }
};

// ... or the k-th vkAllocateMemory call (Result::OutOfDeviceMemory).
struct DeviceFaults {
    const char* what = "vkAllocateMemory call";
    Result expected = Result::OutOfDeviceMemory;
    bool creationAllocates = true;
    int64_t live() const { return gDeviceFaults.live; }
    void arm(uint64_t k) {
        gDeviceFaults.calls = 0;
        gDeviceFaults.failures = 0;
        gDeviceFaults.failAt = k;
    }
    uint64_t disarm() {
        gDeviceFaults.failAt = 0;
        return gDeviceFaults.failures;
    }
};

template <typename Faults, typename Desc, typename Object>
Sweep sweep(Faults faults, Context* context, const Desc& desc, Result (*create)(Context*, const Desc&, Object**),
            void (*destroy)(Object*)) {
    Sweep sweep;
    const int64_t baseline = faults.live();  // the context's own allocations
    for (uint64_t k = 1; k <= kMaxK; ++k) {
        SCOPED_TRACE(std::string("failing ") + faults.what + " " + std::to_string(k));
        faults.arm(k);
        Object* object = reinterpret_cast<Object*>(uintptr_t(1));
        const Result r = create(context, desc, &object);
        if (faults.disarm() == 0) {  // failure k never happened: creation ran to completion
            EXPECT_EQ(r, Result::Success) << resultString(r);
            EXPECT_NE(object, nullptr);
            if (faults.creationAllocates) {
                EXPECT_GT(faults.live(), baseline) << "creation should allocate";
            }
            if (r == Result::Success) destroy(object);
            EXPECT_EQ(faults.live(), baseline) << "destroy leaves allocations";
            sweep.succeededAt = k;
            return sweep;
        }
        EXPECT_EQ(r, faults.expected) << resultString(r);
        EXPECT_EQ(object, nullptr);
        if (r == Result::Success && object) destroy(object);
        EXPECT_EQ(faults.live(), baseline) << "failed creation leaves allocations";
        if (::testing::Test::HasFailure()) return sweep;  // one broken k is enough to report
        ++sweep.failures;
    }
    ADD_FAILURE() << "creation never succeeded within " << kMaxK << " " << faults.what << "s";
    return sweep;
}

// Every creation call that allocates, swept under `faults`; each must fail cleanly at no fewer
// than `minFailures` points. Then the host carries on: normal creations on the same context succeed.
template <typename Faults>
void sweepEveryCreation(Faults faults, Context* context, uint64_t minFailures) {
    const Geometry geometry;
    BakeDesc bake;
    bake.geometry = geometry.desc();
    bake.masks = geometry.masks();
    bake.resolution = 16;
    LightPassDesc light;
    light.geometry = geometry.desc();
    light.masks = geometry.masks();
    light.width = light.height = 16;
    // The instanced API: a foliage mesh and an instanced light pass (ring, instance boxes, layers).
    FoliageMeshDesc mesh;
    mesh.arrays = geometry.desc();
    mesh.masks = geometry.masks();
    InstancedLightPassDesc instanced;
    instanced.width = instanced.height = 16;
    instanced.maxInstances = 8;
    const std::pair<const char*, Sweep> sweeps[] = {
        {"createBake", sweep(faults, context, bake, &createBake, &destroyBake)},
        {"createLightPass", sweep(faults, context, light, &createLightPass, &destroyLightPass)},
        {"createFoliageMesh", sweep(faults, context, mesh, &createFoliageMesh, &destroyFoliageMesh)},
        {"createInstancedLightPass", sweep(faults, context, instanced, &createInstancedLightPass, &destroyLightPass)}};
    for (const auto& [name, result] : sweeps) {
        std::printf("%s: %llu %s failure points, each %s with nothing leaked\n", name,
                    static_cast<unsigned long long>(result.failures), faults.what, resultString(faults.expected));
        EXPECT_GE(result.failures, minFailures) << name;
    }
    Bake* bakeAgain = nullptr;
    EXPECT_EQ(createBake(context, bake, &bakeAgain), Result::Success);
    destroyBake(bakeAgain);
    SingleTreeLightPass* lightAgain = nullptr;
    EXPECT_EQ(createLightPass(context, light, &lightAgain), Result::Success);
    destroyLightPass(lightAgain);
}

}  // namespace

TEST_F(AllocationFailure, CreateBakeAndLightPassHostMemory) {
    Context* context = nullptr;
    ASSERT_EQ(createContext(desc(true), &context), Result::Success);
    sweepEveryCreation(HostFaults{allocator}, context, 3);
    destroyContext(context);
    EXPECT_EQ(allocator.live, 0) << "host allocations outlive the context";
}

TEST_F(AllocationFailure, DeviceMemory) {
    ContextDesc d = desc(false);
    gDeviceFaults.real = d.getDeviceProcAddr;
    gDeviceFaults.realAllocate = reinterpret_cast<PFN_vkAllocateMemory>(d.getDeviceProcAddr(d.device, "vkAllocateMemory"));
    gDeviceFaults.realFree = reinterpret_cast<PFN_vkFreeMemory>(d.getDeviceProcAddr(d.device, "vkFreeMemory"));
    gDeviceFaults.live = 0;
    d.getDeviceProcAddr = &faultyGetDeviceProcAddr;
    Context* context = nullptr;
    ASSERT_EQ(createContext(d, &context), Result::Success);
    sweepEveryCreation(DeviceFaults{}, context, 2);
    destroyContext(context);
    EXPECT_EQ(gDeviceFaults.live, 0);
}
