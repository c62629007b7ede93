// The headless host stand-in for every Vulkan test: its own instance and device (lavapipe by
// default: device type CPU, CANOPY_VK_DEVICE overrides), validation on, and a debug messenger
// that fails the current test on any validation ERROR. CANOPY_SYNC_VALIDATION=1 adds
// synchronization validation. Without a Vulkan device the tests skip (ctest shows them skipped).
#pragma once

#include <gtest/gtest.h>

#include <canopy/canopy.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vulkan_host.h"

namespace canopy::test {

// The process-wide host, created on first use; null when no Vulkan 1.3 device exists.
host::VulkanHost* testHost();
// Number of validation ERROR messages seen so far in this process.
int validationErrorCount();
// Messages Canopy sent to its callback in the current process (most recent last).
const std::vector<std::string>& canopyMessages();
void clearCanopyMessages();
// Whether one of those messages contains `needle` (a refusal naming what it refuses).
bool canopyMessageContains(const std::string& needle);

struct ContextDeleter {
    void operator()(Context* c) const { destroyContext(c); }
};
using ContextPtr = std::unique_ptr<Context, ContextDeleter>;
// A Canopy context on the test host; fails the test if creation fails.
ContextPtr makeContext();
// The callback the tests give Canopy: records messages (see canopyMessages()).
void recordCanopyMessage(MessageSeverity severity, const char* message, void* user);

// A folder for this test process's files, named after the program and its pid (with -DCANOPY_TEST_SPLIT_SYNC=ON the plain
// and .sync variants run in parallel), created on first use and removed when the process's tests end.
std::filesystem::path processTempDir();

// Runs `command` through the shell with its stderr captured into `stderrText` (may be null); returns
// its exit status, -1 when it did not exit normally.
int runCommand(const std::string& command, std::string* stderrText);

// The whole file as text; empty when it cannot be read.
std::string readText(const std::filesystem::path& path);

// Environment variable or fallback.
std::string env(const char* name, const char* fallback = "");

}  // namespace canopy::test

// Skips the current test (reported as skipped by ctest) when no Vulkan device exists.
#define CANOPY_REQUIRE_DEVICE()                                                               \
    do {                                                                                      \
        if (!::canopy::test::testHost()) GTEST_SKIP() << "CANOPY_NO_DEVICE: no Vulkan device"; \
    } while (0)
