#include "experiments/run_directory.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <sstream>

namespace canopy::experiments {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// Every regular file under `root` with its contents (relative path -> text).
std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = Slurp(e.path());
  }
  return files;
}

class RunDirectoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("canopy_rundir_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  void WriteRun(const fs::path& dir, const std::string& text) {
    RunDirectoryWriter w(dir);
    w.Write("metrics.json", text);
    w.Commit();
  }
  fs::path root_;
};

TEST_F(RunDirectoryTest, AppearsOnlyOnCommit) {
  const fs::path dir = root_ / "run";
  {
    RunDirectoryWriter w(dir);
    w.Write("a.txt", "hello");
    EXPECT_FALSE(fs::exists(dir));
  }  // not committed: nothing left behind
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_TRUE(fs::is_empty(root_));
  {
    RunDirectoryWriter w(dir);
    w.Write("a.txt", "first");
    w.Commit();
  }
  EXPECT_EQ(Slurp(dir / "a.txt"), "first");
  EXPECT_EQ(Slurp(dir / kRunManifestName), "canopy run directory 1\na.txt\n");
  {
    RunDirectoryWriter w(dir);
    w.Write("b.txt", "second");
    w.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_EQ(Slurp(dir / "b.txt"), "second");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root_)) ++entries;
  EXPECT_EQ(entries, 1);  // no temporary or moved-aside folder left
}

TEST_F(RunDirectoryTest, NeverTouchesADirectoryOfUserFiles) {
  // The reproduction of the issue: a folder of the user's with a file and a subfolder.
  const fs::path v = root_ / "v";
  Put(v / "notes.txt", "thesis");
  Put(v / "sub" / "data.csv", "1,2,3");
  const auto before = Tree(root_);
  EXPECT_FALSE(WhyNotReplaceable(v).empty());
  EXPECT_THROW(RunDirectoryWriter w(v), std::runtime_error);
  EXPECT_EQ(Tree(root_), before);
  // Nor when its files look like a run's, if the user's own file sits among them.
  const fs::path run = root_ / "run";
  WriteRun(run, "{}");
  Put(run / "my_analysis.py", "print(1)");
  const auto with_run = Tree(root_);
  EXPECT_THROW(RunDirectoryWriter w(run), std::runtime_error);
  EXPECT_EQ(Tree(root_), with_run);
}

TEST_F(RunDirectoryTest, RefusesFilesLinksAndAncestors) {
  const fs::path file = root_ / "thesis.tex";
  Put(file, "text");
  EXPECT_THROW(RunDirectoryWriter w(file), std::runtime_error);
  EXPECT_EQ(Slurp(file), "text");
  const fs::path target = root_ / "target";
  WriteRun(target, "{}");
  const fs::path link = root_ / "link";
  fs::create_directory_symlink(target, link);
  EXPECT_THROW(RunDirectoryWriter w(link), std::runtime_error);
  EXPECT_TRUE(fs::is_symlink(link));
  // --out set to a folder above the user's work (here: the test root, which holds it all).
  const auto before = Tree(root_);
  EXPECT_THROW(RunDirectoryWriter w(root_), std::runtime_error);
  EXPECT_THROW(RunDirectoryWriter w(root_ / "target" / ".."), std::runtime_error);
  EXPECT_EQ(Tree(root_), before);
  // An empty directory is not a run either.
  fs::create_directories(root_ / "empty");
  EXPECT_THROW(RunDirectoryWriter w(root_ / "empty"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(root_ / "empty"));
}

TEST_F(RunDirectoryTest, ReplacesARunWrittenBeforeManifests) {
  const fs::path legacy = root_ / "legacy";
  Put(legacy / "metrics.json", "{}");
  Put(legacy / "trajectory.csv", "t\n");
  Put(legacy / "topdown.png", "png");
  EXPECT_EQ(WhyNotReplaceable(legacy), "");
  WriteRun(legacy, "{\"new\": 1}");
  EXPECT_FALSE(fs::exists(legacy / "trajectory.csv"));
  EXPECT_EQ(Slurp(legacy / "metrics.json"), "{\"new\": 1}");
  // Without metrics.json a folder of such names is no run.
  const fs::path partial = root_ / "partial";
  Put(partial / "trajectory.csv", "t\n");
  EXPECT_FALSE(WhyNotReplaceable(partial).empty());
}

TEST_F(RunDirectoryTest, FilesAddedToTheManifestAreReplacedWithTheRun) {
  const fs::path run = root_ / "run";
  WriteRun(run, "{}");
  Put(run / "render_top.mp4", "video");
  EXPECT_FALSE(WhyNotReplaceable(run).empty());
  AddToRunManifest(run, "render_top.mp4");
  EXPECT_EQ(WhyNotReplaceable(run), "");
  WriteRun(run, "{\"again\": 1}");
  EXPECT_FALSE(fs::exists(run / "render_top.mp4"));
  // A damaged manifest makes the directory no run of ours.
  Put(run / kRunManifestName, "something else\nmetrics.json\n");
  EXPECT_NE(WhyNotReplaceable(run).find("damaged"), std::string::npos);
}

TEST_F(RunDirectoryTest, TempPathTakesPlainNamesOnly) {
  RunDirectoryWriter w(root_ / "run");
  EXPECT_THROW(w.TempPath("../escape"), std::invalid_argument);
  EXPECT_THROW(w.TempPath(".."), std::invalid_argument);
  EXPECT_THROW(w.TempPath(kRunManifestName), std::invalid_argument);
  EXPECT_EQ(w.TempPath("video.mp4").filename(), "video.mp4");
}

TEST(SafePathComponentTest, KeepsOnlyPlainCharacters) {
  EXPECT_EQ(SafePathComponent("forest_diamond"), "forest_diamond");
  EXPECT_EQ(SafePathComponent("../../escaped"), "_.._escaped");
  EXPECT_EQ(SafePathComponent("a b/c"), "a_b_c");
  EXPECT_EQ(SafePathComponent("..."), "unnamed");
  EXPECT_EQ(SafePathComponent(""), "unnamed");
  EXPECT_EQ(SafePathComponent(std::string(300, 'x')).size(), 100u);
  EXPECT_EQ(SafePathComponent("\xc3\xa9t\xc3\xa9"), "__t__");
}

TEST(WriteFileAtomicTest, ReplacesContents) {
  const fs::path p = fs::temp_directory_path() / "canopy_atomic_test.txt";
  WriteFileAtomic(p, "one");
  WriteFileAtomic(p, "two");
  EXPECT_EQ(Slurp(p), "two");
  fs::remove(p);
  EXPECT_THROW(WriteFileAtomic("/nonexistent_dir/x.txt", "x"), std::runtime_error);
}

}  // namespace
}  // namespace canopy::experiments
