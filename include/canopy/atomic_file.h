// canopy::files — files written whole or not at all. Every writer of the project (glTF, EXR, PNG,
// CSV/JSON outputs of the runner) writes into a temporary file in the destination's folder and
// renames it over the destination only once it is complete, so a failed or interrupted run never
// leaves a half-written file. The temporary is in the same folder because rename(2) is atomic
// only within one file system. Standard library only; no function throws.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace canopy::files {

// The temporary for `path`: "DIR/.NAME.tmp-PID.EXT" — same folder, hidden, unique to this process,
// and keeping the extension (writers that choose the format by it still see it).
std::string temporaryPathFor(const std::string& path);

// Renames the finished `temp` over `path`. On failure removes `temp` and returns false with
// *error = "<path>: could not move the finished file into place (<reason>)".
bool moveIntoPlace(const std::string& temp, const std::string& path, std::string* error);

// Writes `path` atomically: `write(temp, error)` fills the temporary and returns true once it is
// complete and closed; then moveIntoPlace. When `write` returns false (its *error kept) or throws,
// or the destination is a directory, the temporary is removed and false returned with *error
// naming `path`. Nothing is left behind on any failure.
using FileWriter = std::function<bool(const std::string& temp, std::string* error)>;
bool writeAtomically(const std::string& path, const FileWriter& write, std::string* error);

// writeAtomically for a text (or any byte) string.
bool writeTextAtomically(const std::string& path, const std::string& text, std::string* error);

// Several outputs that appear together or not at all (`canopy bake`'s glTF, CSV and report):
// stage() hands out each output's temporary, commit() moves them all into place once every one was
// written, and whatever was not committed is removed when the object goes away.
class StagedFiles {
public:
    StagedFiles() = default;
    StagedFiles(const StagedFiles&) = delete;
    StagedFiles& operator=(const StagedFiles&) = delete;
    ~StagedFiles();
    std::string stage(const std::string& path);   // the temporary to write `path` into
    // stage(path) and write `text` into it; false with *error naming `path` when that fails.
    bool stageText(const std::string& path, const std::string& text, std::string* error);
    bool commit(std::string* error);              // false: *error names the output that failed

private:
    struct Entry {
        std::string temp, path;
    };
    std::vector<Entry> entries_;
};

}  // namespace canopy::files
