// canopy::files against the file system itself: after every call the folder holds exactly the
// files that should exist, with their full contents, and no temporary.
#include <canopy/atomic_file.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

namespace {

namespace fs = std::filesystem;

// A fresh, empty folder per test.
fs::path freshDir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("canopy_atomic_file_" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::set<std::string> namesIn(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

std::string contents(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TEST(AtomicFile, TemporaryIsHiddenBesideTheFileAndKeepsTheExtension) {
    const std::string temp = canopy::files::temporaryPathFor("/some/dir/out.glb");
    EXPECT_EQ(fs::path(temp).parent_path(), fs::path("/some/dir"));
    EXPECT_EQ(fs::path(temp).extension(), ".glb");
    EXPECT_EQ(fs::path(temp).filename().string().rfind(".out.tmp-", 0), 0u) << temp;
}

TEST(AtomicFile, WritesTheWholeFileAndLeavesNoTemporary) {
    const fs::path dir = freshDir("ok");
    const fs::path target = dir / "a.txt";
    std::ofstream(target) << "old contents";
    std::string error;
    ASSERT_TRUE(canopy::files::writeTextAtomically(target.string(), "new contents\n", &error)) << error;
    EXPECT_EQ(contents(target), "new contents\n");
    EXPECT_EQ(namesIn(dir), std::set<std::string>{"a.txt"});
}

TEST(AtomicFile, EveryFailureLeavesTheOldFileAndNoTemporary) {
    const fs::path dir = freshDir("fail");
    const fs::path target = dir / "a.bin";
    std::ofstream(target) << "old";
    const std::string path = target.string();
    std::string error;
    // The writer fills part of the temporary, then refuses.
    EXPECT_FALSE(canopy::files::writeAtomically(
        path,
        [](const std::string& temp, std::string* why) {
            std::ofstream(temp) << "half";
            *why = "refused by the writer";
            return false;
        },
        &error));
    EXPECT_EQ(error, "refused by the writer");
    // The writer throws after writing part of the temporary.
    EXPECT_FALSE(canopy::files::writeAtomically(
        path,
        [](const std::string& temp, std::string*) -> bool {
            std::ofstream(temp) << "half";
            throw std::runtime_error("disk on fire");
        },
        &error));
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_NE(error.find("disk on fire"), std::string::npos) << error;
    EXPECT_EQ(contents(target), "old");
    EXPECT_EQ(namesIn(dir), std::set<std::string>{"a.bin"});
    // A folder in the way is named and left alone.
    fs::create_directory(dir / "sub");
    EXPECT_FALSE(canopy::files::writeTextAtomically((dir / "sub").string(), "x", &error));
    EXPECT_NE(error.find("is a directory"), std::string::npos) << error;
    // A folder that does not exist: the temporary cannot be made, nothing appears anywhere.
    EXPECT_FALSE(canopy::files::writeTextAtomically((dir / "missing" / "b.txt").string(), "x", &error));
    EXPECT_NE(error.find("b.txt"), std::string::npos) << error;
    EXPECT_EQ(namesIn(dir), (std::set<std::string>{"a.bin", "sub"}));
}

TEST(AtomicFile, StagedFilesAppearTogetherOrNotAtAll) {
    const fs::path dir = freshDir("staged");
    std::string error;
    {
        canopy::files::StagedFiles staged;
        ASSERT_TRUE(staged.stageText((dir / "a.csv").string(), "a", &error)) << error;
        ASSERT_TRUE(staged.stageText((dir / "b.json").string(), "b", &error)) << error;
        EXPECT_EQ(namesIn(dir).size(), 2u);   // the two temporaries
        EXPECT_EQ(namesIn(dir).count("a.csv"), 0u);
    }  // never committed
    EXPECT_TRUE(namesIn(dir).empty());
    {
        canopy::files::StagedFiles staged;
        ASSERT_TRUE(staged.stageText((dir / "a.csv").string(), "a", &error)) << error;
        std::ofstream(staged.stage((dir / "b.json").string())) << "b";
        ASSERT_TRUE(staged.commit(&error)) << error;
    }
    EXPECT_EQ(namesIn(dir), (std::set<std::string>{"a.csv", "b.json"}));
    EXPECT_EQ(contents(dir / "a.csv"), "a");
    EXPECT_EQ(contents(dir / "b.json"), "b");
    // A stage whose temporary was never written cannot be committed: named, and the rest removed.
    {
        canopy::files::StagedFiles staged;
        staged.stage((dir / "c.txt").string());
        ASSERT_TRUE(staged.stageText((dir / "d.txt").string(), "d", &error)) << error;
        EXPECT_FALSE(staged.commit(&error));
        EXPECT_NE(error.find("c.txt"), std::string::npos) << error;
    }
    EXPECT_EQ(namesIn(dir), (std::set<std::string>{"a.csv", "b.json"}));
}

}  // namespace
