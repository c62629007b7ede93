// The host contract: context creation succeeds on the test device, refuses devices and
// descriptions that lack what Canopy needs, and names what is missing.
#include <canopy/canopy.h>

#include <cstring>

#include "test_host.h"

using namespace canopy;

namespace {

PFN_vkGetDeviceProcAddr gRealGetDeviceProcAddr = nullptr;
const char* gHiddenFunction = nullptr;
PFN_vkVoidFunction VKAPI_CALL hidingGetDeviceProcAddr(VkDevice device, const char* name) {
    if (gHiddenFunction && std::strcmp(name, gHiddenFunction) == 0) return nullptr;
    return gRealGetDeviceProcAddr(device, name);
}

}  // namespace

TEST(Version, MacrosMatchRuntime) {
    const Version v = runtimeVersion();
    EXPECT_EQ(v.major, uint32_t(CANOPY_VERSION_MAJOR));
    EXPECT_EQ(v.minor, uint32_t(CANOPY_VERSION_MINOR));
    EXPECT_EQ(v.patch, uint32_t(CANOPY_VERSION_PATCH));
}

TEST(ResultString, NamesEveryResult) {
    EXPECT_STREQ(resultString(Result::Success), "Success");
    EXPECT_STREQ(resultString(Result::Unsupported), "Unsupported");
    EXPECT_STREQ(resultString(Result::MissingFunction), "MissingFunction");
    EXPECT_STREQ(resultString(Result::OutOfDeviceMemory), "OutOfDeviceMemory");
    EXPECT_STREQ(resultString(static_cast<Result>(999)), "UnknownResult");
}

TEST(Context, CreatesOnTestDevice) {
    CANOPY_REQUIRE_DEVICE();
    test::ContextPtr context = test::makeContext();
    ASSERT_NE(context, nullptr);
}

TEST(Context, RefusesNullHandles) {
    test::clearCanopyMessages();
    ContextDesc desc;
    desc.messageCallback = test::recordCanopyMessage;
    Context* context = nullptr;
    EXPECT_EQ(createContext(desc, &context), Result::InvalidArgument);
    EXPECT_EQ(context, nullptr);
    EXPECT_TRUE(test::canopyMessageContains("instance"));
}

TEST(Context, RefusesMissingProcAddr) {
    CANOPY_REQUIRE_DEVICE();
    test::clearCanopyMessages();
    ContextDesc desc = test::testHost()->contextDesc(test::recordCanopyMessage);
    desc.getDeviceProcAddr = nullptr;
    Context* context = nullptr;
    EXPECT_EQ(createContext(desc, &context), Result::MissingFunction);
    EXPECT_TRUE(test::canopyMessageContains("vkGetDeviceProcAddr"));
}

TEST(Context, RefusesMissingDeviceFunctionAndNamesIt) {
    CANOPY_REQUIRE_DEVICE();
    test::clearCanopyMessages();
    ContextDesc desc = test::testHost()->contextDesc(test::recordCanopyMessage);
    gRealGetDeviceProcAddr = desc.getDeviceProcAddr;
    gHiddenFunction = "vkCmdPipelineBarrier2";
    desc.getDeviceProcAddr = hidingGetDeviceProcAddr;
    Context* context = nullptr;
    EXPECT_EQ(createContext(desc, &context), Result::MissingFunction);
    EXPECT_EQ(context, nullptr);
    EXPECT_TRUE(test::canopyMessageContains("vkCmdPipelineBarrier2"));
    gHiddenFunction = nullptr;
}

namespace {

// A device created without one required Vulkan 1.3 feature: createContext refuses it as Unsupported,
// hands back no context and names the feature.
void expectRefusedWithout(void (*disable)(host::HostOptions*), const char* feature) {
    host::HostOptions options;
    disable(&options);
    std::string error;
    auto limited = host::VulkanHost::create(options, &error);
    ASSERT_NE(limited, nullptr) << error;
    test::clearCanopyMessages();
    Context* context = nullptr;
    EXPECT_EQ(createContext(limited->contextDesc(test::recordCanopyMessage), &context), Result::Unsupported);
    EXPECT_EQ(context, nullptr);
    EXPECT_TRUE(test::canopyMessageContains(feature)) << feature;
}

}  // namespace

TEST(Context, RefusesDeviceWithoutDynamicRenderingAndNamesTheFeature) {
    CANOPY_REQUIRE_DEVICE();
    expectRefusedWithout([](host::HostOptions* o) { o->disableDynamicRendering = true; }, "dynamicRendering");
}

TEST(Context, RefusesDeviceWithoutSynchronization2AndNamesTheFeature) {
    CANOPY_REQUIRE_DEVICE();
    expectRefusedWithout([](host::HostOptions* o) { o->disableSynchronization2 = true; }, "synchronization2");
}

TEST(Context, RefusesOutOfRangeQueueFamily) {
    CANOPY_REQUIRE_DEVICE();
    test::clearCanopyMessages();
    ContextDesc desc = test::testHost()->contextDesc(test::recordCanopyMessage);
    desc.queueFamilyIndex = 1000;
    Context* context = nullptr;
    EXPECT_EQ(createContext(desc, &context), Result::InvalidArgument);
    EXPECT_TRUE(test::canopyMessageContains("queueFamilyIndex"));
}
