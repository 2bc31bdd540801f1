#pragma once

#include <filesystem>
#include <map>
#include <string>

namespace canopy::experiments {

/// Writes `contents` to `path` atomically: a temporary file in the same folder, then a rename.
/// Throws std::runtime_error on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

/// Builds a run directory in a temporary sibling folder and moves it into place on Commit, so a
/// reader never sees a half-written run. Destroying an uncommitted one removes the temporary.
class RunDirectoryWriter {
 public:
  explicit RunDirectoryWriter(std::filesystem::path final_dir);
  ~RunDirectoryWriter();
  RunDirectoryWriter(const RunDirectoryWriter&) = delete;
  RunDirectoryWriter& operator=(const RunDirectoryWriter&) = delete;

  /// Path of a file inside the temporary directory (for writers that need a path, e.g. video).
  std::filesystem::path TempPath(const std::string& name) const { return temp_dir_ / name; }
  void Write(const std::string& name, const std::string& contents);
  /// Replaces any existing final_dir with the temporary directory.
  void Commit();
  const std::filesystem::path& final_dir() const { return final_dir_; }

 private:
  std::filesystem::path final_dir_;
  std::filesystem::path temp_dir_;
  bool committed_ = false;
};

}  // namespace canopy::experiments
