#include "experiments/run_directory.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace canopy::experiments {

namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestMagic = "canopy run directory 1";

// The files a run wrote before run directories carried a manifest.
constexpr std::array<const char*, 9> kLegacyRunFiles = {
    "scenario.yaml", "world.json",  "trajectory.csv",   "events.csv",        "metrics.json",
    "topdown.png",   "video.mp4",   "map_occupied.csv", "map_esdf_slice.png"};

bool IsPlainName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

// A fresh directory "<parent>/.<name><tag><pid>-XXXXXX" that nobody else can have made; the
// pid lets a later run tell a writer that died (SIGKILL, power loss) from a live one.
fs::path MakeUniqueDirectory(const fs::path& parent, const std::string& name, const char* tag) {
  std::string pattern =
      (parent / ("." + name + tag + std::to_string(::getpid()) + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot create a temporary directory in " + parent.string());
  }
  return pattern;
}

// The pid in a temporary directory's name "." + name + tag + "<pid>-XXXXXX", or 0 when the
// name is not of that form.
pid_t WriterPid(const std::string& entry, const std::string& name, const char* tag) {
  const std::string prefix = "." + name + tag;
  if (entry.rfind(prefix, 0) != 0) return 0;
  const std::string rest = entry.substr(prefix.size());
  const size_t dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || rest.size() != dash + 7) return 0;
  pid_t pid = 0;
  for (size_t k = 0; k < dash; ++k) {
    if (rest[k] < '0' || rest[k] > '9' || pid > 100000000) return 0;
    pid = pid * 10 + (rest[k] - '0');
  }
  return pid;
}

// See RemoveDeadWritersFolders.
void RemoveDeadWriters(const fs::path& final_dir) {
  std::error_code ec;
  const std::string name = final_dir.filename().string();
  for (fs::directory_iterator it(final_dir.parent_path(), ec), end; !ec && it != end;
       it.increment(ec)) {
    const pid_t pid = WriterPid(it->path().filename().string(), name, ".partial-");
    if (pid <= 0 || pid == ::getpid() || !fs::is_directory(it->symlink_status())) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    bool plain = true;
    std::error_code list_ec;
    for (fs::directory_iterator f(it->path(), list_ec), fend; !list_ec && f != fend;
         f.increment(list_ec)) {
      plain = plain && fs::is_regular_file(f->symlink_status());
    }
    std::error_code rm_ec;
    if (plain && !list_ec) fs::remove_all(it->path(), rm_ec);
  }
}

// Reads the manifest of `dir` into *files; false when it has none. *damaged: the manifest is
// not one Canopy wrote.
bool ReadManifest(const fs::path& dir, std::set<std::string>* files, bool* damaged) {
  const fs::path manifest = dir / kRunManifestName;
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(manifest, ec))) return false;
  std::ifstream in(manifest);
  std::string line;
  *damaged = !std::getline(in, line) || line != kManifestMagic;
  while (!*damaged && std::getline(in, line)) {
    if (!IsPlainName(line)) {
      *damaged = true;
    } else {
      files->insert(line);
    }
  }
  return true;
}

// Removes the files of a run directory that was moved aside, then the directory if it is
// empty; what it does not know stays.
void RemoveRunFiles(const fs::path& dir) {
  std::set<std::string> files;
  bool damaged = false;
  if (!ReadManifest(dir, &files, &damaged)) {
    files.insert(kLegacyRunFiles.begin(), kLegacyRunFiles.end());
  }
  std::error_code ec;
  for (const std::string& f : files) fs::remove(dir / f, ec);
  fs::remove(dir / kRunManifestName, ec);
  fs::remove(dir, ec);  // fails, harmlessly, unless empty
}

}  // namespace

void WriteFileAtomic(const fs::path& path, const std::string& contents) {
  const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    if (!out.good()) throw std::runtime_error("write failed: " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

std::string WhyNotReplaceable(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(dir, ec);
  if (status.type() == fs::file_type::not_found) return "";
  if (ec) return "cannot be inspected: " + ec.message();
  if (fs::is_symlink(status)) return "is a symbolic link, not a run directory of Canopy";
  if (!fs::is_directory(status)) return "exists and is not a run directory of Canopy";
  std::set<std::string> listed;
  bool damaged = false;
  const bool has_manifest = ReadManifest(dir, &listed, &damaged);
  if (damaged) return "has a damaged " + std::string(kRunManifestName) + " manifest";
  if (!has_manifest) listed.insert(kLegacyRunFiles.begin(), kLegacyRunFiles.end());
  bool has_metrics = false;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name == kRunManifestName) continue;
    if (!listed.count(name) || !fs::is_regular_file(it->symlink_status())) {
      return "exists and is not a run directory of Canopy (it holds '" + name +
             "', which no run wrote there)";
    }
    has_metrics = has_metrics || name == "metrics.json";
  }
  if (ec) return "cannot be listed: " + ec.message();
  if (!has_manifest && !has_metrics) return "exists and is not a run directory of Canopy";
  return "";
}

void RemoveDeadWritersFolders(const fs::path& final_dir) {
  RemoveDeadWriters(fs::absolute(final_dir).lexically_normal());
}

std::string SafePathComponent(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-';
    out.push_back(plain ? c : '_');
  }
  out.erase(0, out.find_first_not_of('.'));
  if (out.size() > 100) out.resize(100);
  return out.empty() ? "unnamed" : out;
}

RunDirectoryWriter::RunDirectoryWriter(fs::path final_dir)
    : final_dir_(fs::absolute(final_dir).lexically_normal()) {
  if (final_dir_.filename().empty()) final_dir_ = final_dir_.parent_path();
  const std::string why = WhyNotReplaceable(final_dir_);
  if (!why.empty()) {
    throw std::runtime_error(final_dir.string() + ": " + why +
                             "; nothing was written. Choose another output directory.");
  }
  if (final_dir_ == final_dir_.root_path()) {
    throw std::runtime_error(final_dir.string() + ": not a usable run directory");
  }
  const fs::path parent = final_dir_.parent_path();
  fs::create_directories(parent);
  RemoveDeadWriters(final_dir_);
  temp_dir_ = MakeUniqueDirectory(parent, final_dir_.filename().string(), ".partial-");
}

RunDirectoryWriter::~RunDirectoryWriter() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_dir_, ec);  // made by this writer, holds only what it wrote
  }
}

fs::path RunDirectoryWriter::TempPath(const std::string& name) const {
  if (!IsPlainName(name) || name == kRunManifestName) {
    throw std::invalid_argument("RunDirectoryWriter::TempPath: '" + name +
                                "' is not a plain file name");
  }
  return temp_dir_ / name;
}

void RunDirectoryWriter::Write(const std::string& name, const std::string& contents) {
  WriteFileAtomic(TempPath(name), contents);
}

void AddToRunManifest(const fs::path& dir, const std::string& name) {
  std::set<std::string> files;
  bool damaged = false;
  if (!IsPlainName(name) || !ReadManifest(dir, &files, &damaged) || damaged) return;
  files.insert(name);
  std::string text = std::string(kManifestMagic) + "\n";
  for (const std::string& f : files) text += f + "\n";
  WriteFileAtomic(dir / kRunManifestName, text);
}

void RunDirectoryWriter::Commit() {
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(temp_dir_)) {
    if (e.is_regular_file()) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  std::ostringstream manifest;
  manifest << kManifestMagic << "\n";
  for (const std::string& n : names) manifest << n << "\n";
  WriteFileAtomic(temp_dir_ / kRunManifestName, manifest.str());

  const std::string why = WhyNotReplaceable(final_dir_);
  if (!why.empty()) throw std::runtime_error(final_dir_.string() + ": " + why);
  std::error_code ec;
  fs::path old;
  if (fs::symlink_status(final_dir_).type() != fs::file_type::not_found) {
    old = MakeUniqueDirectory(final_dir_.parent_path(), final_dir_.filename().string(), ".old-");
    fs::rename(final_dir_, old, ec);  // onto the empty directory just made
    if (ec) {
      fs::remove(old);
      throw std::runtime_error("cannot move aside " + final_dir_.string() + ": " + ec.message());
    }
  }
  fs::rename(temp_dir_, final_dir_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, final_dir_);
    throw std::runtime_error("cannot create " + final_dir_.string() + ": " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) RemoveRunFiles(old);
}

}  // namespace canopy::experiments
