#include <canopy/atomic_file.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace canopy::files {

namespace fs = std::filesystem;

namespace {

// Writes `text` to `file` (a temporary); false with *error naming `path`, the file the user asked for.
bool writeBytes(const std::string& file, const std::string& text, const std::string& path, std::string* error) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (out) out.write(text.data(), std::streamsize(text.size()));
    if (out) out.close();
    if (out) return true;
    if (error) *error = path + ": could not write the file";
    return false;
}

}  // namespace

std::string temporaryPathFor(const std::string& path) {
    const fs::path p(path);
    // Appended piece by piece: `"." + std::string` (operator+(const char*, string&&)) makes GCC 12 at -O3 warn
    // -Wrestrict inside libstdc++'s insert, a false positive (GCC bug 105329).
    std::string name = ".";
    name += p.stem().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    name += p.extension().string();
    return (p.parent_path() / name).string();
}

bool moveIntoPlace(const std::string& temp, const std::string& path, std::string* error) {
    std::error_code ec;
    fs::rename(temp, path, ec);
    if (!ec) return true;
    std::error_code ignored;
    fs::remove(temp, ignored);
    if (error) *error = path + ": could not move the finished file into place (" + ec.message() + ")";
    return false;
}

bool writeAtomically(const std::string& path, const FileWriter& write, std::string* error) {
    std::string problem;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        problem = path + ": is a directory";
    } else {
        const std::string temp = temporaryPathFor(path);
        bool written = false;
        try {
            written = write(temp, &problem);
        } catch (const std::exception& e) {
            problem = path + ": writing failed (" + e.what() + ")";
        } catch (...) {
            problem = path + ": writing failed";
        }
        if (written) return moveIntoPlace(temp, path, error);
        if (problem.empty()) problem = path + ": writing failed";
        fs::remove(temp, ec);
    }
    if (error) *error = problem;
    return false;
}

bool writeTextAtomically(const std::string& path, const std::string& text, std::string* error) {
    return writeAtomically(
        path, [&](const std::string& temp, std::string* problem) { return writeBytes(temp, text, path, problem); }, error);
}

StagedFiles::~StagedFiles() {
    std::error_code ec;
    for (const Entry& e : entries_) fs::remove(e.temp, ec);
}

std::string StagedFiles::stage(const std::string& path) {
    entries_.push_back({temporaryPathFor(path), path});
    return entries_.back().temp;
}

bool StagedFiles::stageText(const std::string& path, const std::string& text, std::string* error) {
    return writeBytes(stage(path), text, path, error);
}

bool StagedFiles::commit(std::string* error) {
    for (size_t i = 0; i < entries_.size(); ++i) {
        if (!moveIntoPlace(entries_[i].temp, entries_[i].path, error)) {
            entries_.erase(entries_.begin(), entries_.begin() + std::ptrdiff_t(i) + 1);
            return false;
        }
    }
    entries_.clear();
    return true;
}

}  // namespace canopy::files
