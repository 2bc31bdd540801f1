#include "experiments/run_directory.h"

#include <gtest/gtest.h>

#include <fstream>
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

TEST(RunDirectoryTest, AppearsOnlyOnCommit) {
  const fs::path root = fs::temp_directory_path() / "canopy_rundir_test";
  fs::remove_all(root);
  const fs::path dir = root / "run";
  {
    RunDirectoryWriter w(dir);
    w.Write("a.txt", "hello");
    EXPECT_FALSE(fs::exists(dir));
  }  // not committed: nothing left behind
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_TRUE(fs::is_empty(root));
  {
    RunDirectoryWriter w(dir);
    w.Write("a.txt", "first");
    w.Commit();
  }
  EXPECT_EQ(Slurp(dir / "a.txt"), "first");
  {
    RunDirectoryWriter w(dir);
    w.Write("b.txt", "second");
    w.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_EQ(Slurp(dir / "b.txt"), "second");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root)) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(root);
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
