#include "test_host.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <mutex>

#include <errno.h>
#include <sys/wait.h>
#include <unistd.h>

namespace canopy::test {

namespace {

int gErrors = 0;
std::vector<std::string> gCanopyMessages;
std::unique_ptr<host::VulkanHost> gHost;
bool gTried = false;

// Messages that are not about the code under test (version-gated, by message id).
bool knownFalsePositive(const char* id, const char* message) {
    // The loader reports layers enabled through the environment as a WARNING/ERROR-looking line.
    if (std::strstr(message, "loader_") == message) return true;
    (void)id;
    return false;
}

void onValidation(VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
    const bool error = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    if (error && !knownFalsePositive(id, message)) {
        ++gErrors;
        std::fprintf(stderr, "VALIDATION ERROR [%s] %s\n", id, message);
        ADD_FAILURE() << "validation error [" << id << "] " << message;
    } else {
        std::fprintf(stderr, "validation %s [%s] %s\n", error ? "error (ignored)" : "warning", id, message);
    }
}

std::filesystem::path gTempDir;

class HostEnvironment : public ::testing::Environment {
public:
    void TearDown() override {
        if (!gTempDir.empty()) {
            std::error_code ec;
            std::filesystem::remove_all(gTempDir, ec);
        }
        // Destroying the device is where the layer reports leaked objects: count those too.
        gHost.reset();
        if (gErrors > 0) ADD_FAILURE() << gErrors << " validation error(s) in this process";
    }
};

const auto* gEnvironment = ::testing::AddGlobalTestEnvironment(new HostEnvironment);

}  // namespace

std::filesystem::path processTempDir() {
    if (gTempDir.empty()) {
        gTempDir = std::filesystem::temp_directory_path() /
                   (std::string("canopy_") + program_invocation_short_name + "_" + std::to_string(::getpid()));
        std::filesystem::create_directories(gTempDir);
    }
    return gTempDir;
}

int runCommand(const std::string& command, std::string* stderrText) {
    static int serial = 0;
    const std::filesystem::path errPath = processTempDir() / ("stderr-" + std::to_string(++serial) + ".txt");
    const int status = std::system((command + " 2> '" + errPath.string() + "'").c_str());
    if (stderrText) *stderrText = readText(errPath);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string readText(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

std::string env(const char* name, const char* fallback) {
    const char* v = std::getenv(name);
    return v ? v : fallback;
}

host::VulkanHost* testHost() {
    if (!gTried) {
        gTried = true;
        host::HostOptions options;
        options.validation = env("CANOPY_VALIDATION", "1") != "0";
        options.synchronizationValidation = env("CANOPY_SYNC_VALIDATION", "0") == "1";
        options.onValidationMessage = onValidation;
        std::string error;
        gHost = host::VulkanHost::create(options, &error);
        if (gHost)
            std::fprintf(stderr, "test host: %s, validation %s%s\n", gHost->deviceDescription().c_str(),
                         options.validation ? "on" : "off", options.synchronizationValidation ? " + synchronization" : "");
        else if (!env("CANOPY_VK_DEVICE").empty()) {
            // A device asked for by name that is not there: fail (the devices present are in the
            // message) rather than skip, so a misspelt name cannot turn the suite into skips.
            std::fprintf(stderr, "error: %s\n", error.c_str());
            std::exit(3);
        } else
            std::fprintf(stderr, "CANOPY_NO_DEVICE: %s\n", error.c_str());
    }
    return gHost.get();
}

int validationErrorCount() { return gErrors; }

const std::vector<std::string>& canopyMessages() { return gCanopyMessages; }

bool canopyMessageContains(const std::string& needle) {
    for (const std::string& m : gCanopyMessages)
        if (m.find(needle) != std::string::npos) return true;
    return false;
}
void clearCanopyMessages() { gCanopyMessages.clear(); }

void recordCanopyMessage(MessageSeverity severity, const char* message, void*) {
    gCanopyMessages.emplace_back(message);
    std::fprintf(stderr, "canopy %s: %s\n",
                 severity == MessageSeverity::Error ? "error" : severity == MessageSeverity::Warning ? "warning" : "info",
                 message);
}

ContextPtr makeContext() {
    host::VulkanHost* h = testHost();
    if (!h) return nullptr;
    Context* context = nullptr;
    const Result r = createContext(h->contextDesc(recordCanopyMessage, nullptr), &context);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    return ContextPtr(context);
}

}  // namespace canopy::test
