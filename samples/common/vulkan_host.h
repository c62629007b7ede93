// An engine-style host for the samples and the tests: it owns the instance, device, queue and
// command pool, and hands Canopy a ContextDesc. Uses volk (linked here, in the host, not in Canopy).
#pragma once

#include <canopy/canopy.h>

#include <volk.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace canopy::host {

struct HostOptions {
    bool validation = false;            // enable VK_LAYER_KHRONOS_validation
    bool synchronizationValidation = false;
    bool preferCpuDevice = true;        // lavapipe first; CANOPY_VK_DEVICE=<substring|index> overrides
    // Debug messenger callback (validation only). Return value ignored.
    std::function<void(VkDebugUtilsMessageSeverityFlagBitsEXT, const char* id, const char* message)> onValidationMessage;
    // For refusal tests: create the device without these Vulkan 1.3 features.
    bool disableDynamicRendering = false;
    bool disableSynchronization2 = false;
};

struct HostBuffer {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    void* mapped = nullptr;
};

struct HostImage {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent2D extent{};
};

// One image barrier through synchronization2 (first mip, first layer) / one global memory barrier:
// the host-side helpers the renderer, the samples and the test helpers share.
// layoutBarrier: the same over any subresource range (layered images).
void layoutBarrier(VkCommandBuffer cmd, VkImage image, const VkImageSubresourceRange& range, VkImageLayout from,
                   VkImageLayout to, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess);
void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout oldLayout,
                  VkImageLayout newLayout, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                  VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess, uint32_t layerCount = 1);
void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess);

// The one device choice of every host built on VulkanHost (the runner, the tests, the bench tools):
// CANOPY_VK_DEVICE (`wanted`: an index or a substring of the device name) > the CPU device type
// (lavapipe) when preferCpu > the first Vulkan 1.3 device. Null with `error` set when nothing fits;
// when a named device is absent the error lists the devices present ("0: llvmpipe (...) [cpu]").
VkPhysicalDevice choosePhysicalDevice(VkInstance instance, bool preferCpu, const char* wanted, std::string* error);

class VulkanHost {
public:
    // Returns null with `error` set when no instance or no Vulkan 1.3 device can be had.
    static std::unique_ptr<VulkanHost> create(const HostOptions& options, std::string* error);
    ~VulkanHost();
    VulkanHost(const VulkanHost&) = delete;
    VulkanHost& operator=(const VulkanHost&) = delete;

    VkInstance instance() const { return instance_; }
    VkPhysicalDevice physicalDevice() const { return physicalDevice_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    uint32_t queueFamily() const { return queueFamily_; }
    const VkPhysicalDeviceProperties& properties() const { return properties_; }
    const std::string& deviceDescription() const { return description_; }  // name, driver, API
    // The enabled feature chain (VkPhysicalDeviceFeatures2 -> 1.2 -> 1.3), for ContextDesc.
    const VkPhysicalDeviceFeatures2* enabledFeatures() const { return &features2_; }

    ContextDesc contextDesc(MessageCallback callback = nullptr, void* user = nullptr) const;

    // Records with `record` into a fresh primary command buffer, submits, waits for the fence.
    VkResult submitAndWait(const std::function<void(VkCommandBuffer)>& record);

    HostBuffer createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible);
    void destroy(HostBuffer& buffer);
    // `layers` > 1 or `arrayView`: a 2D-array image whose view is VK_IMAGE_VIEW_TYPE_2D_ARRAY over every layer.
    HostImage createImage(VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect,
                          uint32_t layers = 1, bool arrayView = false);
    void destroy(HostImage& image);
    uint32_t memoryType(uint32_t typeBits, VkMemoryPropertyFlags flags) const;

    // Copies a 2D colour image (in `layout`, left in `layout`) to host memory; bytes per texel from format.
    std::vector<uint8_t> readImage(VkImage image, VkFormat format, VkExtent2D extent, VkImageLayout layout,
                                   uint32_t layer = 0);

private:
    VulkanHost() = default;
    // Instance level.
    VkInstance instance_{};
    VkDebugUtilsMessengerEXT messenger_{};
    PFN_vkDestroyDebugUtilsMessengerEXT destroyMessenger_{};
    VkPhysicalDevice physicalDevice_{};
    // Device level: the device, its one queue, and the pool and fence of submitAndWait.
    VkDevice device_{};
    VkQueue queue_{};
    uint32_t queueFamily_{};
    VkCommandPool pool_{};
    VkFence fence_{};
    VkPhysicalDeviceProperties properties_{};
    VkPhysicalDeviceMemoryProperties memory_{};
    VkPhysicalDeviceVulkan13Features features13_{};  // sTypes set in create()
    VkPhysicalDeviceVulkan12Features features12_{};
    VkPhysicalDeviceFeatures2 features2_{};
    std::string description_;
    std::unique_ptr<HostOptions> options_;
    static VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                        VkDebugUtilsMessageTypeFlagsEXT types,
                                                        const VkDebugUtilsMessengerCallbackDataEXT* data, void* user);
};

}  // namespace canopy::host
