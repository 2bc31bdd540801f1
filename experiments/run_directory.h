#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace canopy::experiments {

/// Writes `contents` to `path` atomically: a temporary file in the same folder, then a rename.
/// Throws std::runtime_error on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

/// Name of the manifest a committed run directory holds: a magic line, then one line per file
/// the run wrote. Only the files it lists are ever removed when the run is replaced.
inline constexpr const char* kRunManifestName = ".canopy-run";

/// Why `dir` may not be replaced by a run, or "" when it may: it does not exist, or it is a run
/// directory of Canopy (a directory, not a link, that holds only regular files that its
/// manifest lists; or, written before manifests existed, only the files a run writes and its
/// metrics.json).
std::string WhyNotReplaceable(const std::filesystem::path& dir);

/// Lists `name` in the manifest of the run directory `dir` (a file that a later command, such as
/// `canopy render`, wrote into it), so that replacing the run removes it too. Does nothing when
/// `dir` has no intact manifest.
void AddToRunManifest(const std::filesystem::path& dir, const std::string& name);

/// Removes the temporary folders of earlier RunDirectoryWriters of `final_dir` whose process has
/// died (killed before it could clean up); only folders that hold nothing but plain files.
void RemoveDeadWritersFolders(const std::filesystem::path& final_dir);

/// `name` made safe as one path component: bytes outside [A-Za-z0-9._-] become '_', leading
/// dots are dropped, at most 100 bytes; "unnamed" when nothing is left.
std::string SafePathComponent(const std::string& name);

/// Builds a run directory in a temporary sibling folder and moves it into place on Commit, so a
/// reader never sees a half-written run. Never removes anything it did not create: the target
/// must not exist or be a run directory of Canopy (WhyNotReplaceable), checked when the writer
/// is made and again on Commit; a replaced run loses only the files its manifest lists.
/// Destroying an uncommitted writer removes its temporary folder; a new writer removes those of
/// earlier writers of the same target whose process has died.
class RunDirectoryWriter {
 public:
  /// Throws std::runtime_error when `final_dir` may not be replaced or the temporary folder
  /// cannot be made.
  explicit RunDirectoryWriter(std::filesystem::path final_dir);
  ~RunDirectoryWriter();
  RunDirectoryWriter(const RunDirectoryWriter&) = delete;
  RunDirectoryWriter& operator=(const RunDirectoryWriter&) = delete;

  /// Path of a file inside the temporary directory (for writers that need a path, e.g. video);
  /// `name` must be a plain file name. The file is listed in the manifest once it exists.
  std::filesystem::path TempPath(const std::string& name) const;
  void Write(const std::string& name, const std::string& contents);
  /// Writes the manifest and moves the temporary directory to final_dir, replacing a previous
  /// run there. Throws std::runtime_error when final_dir has meanwhile become something else.
  void Commit();
  const std::filesystem::path& final_dir() const { return final_dir_; }

 private:
  std::filesystem::path final_dir_;
  std::filesystem::path temp_dir_;
  bool committed_ = false;
};

}  // namespace canopy::experiments
