#include "experiments/run_directory.h"

#include <unistd.h>

#include <fstream>
#include <stdexcept>

namespace canopy::experiments {

namespace fs = std::filesystem;

namespace {
// ".<name><suffix><pid>", built by appending (GCC 12 warns falsely on "." + std::string).
std::string HiddenSibling(const fs::path& dir, const char* suffix) {
  std::string name(".");
  name.append(dir.filename().string());
  name.append(suffix);
  name.append(std::to_string(::getpid()));
  return name;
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

RunDirectoryWriter::RunDirectoryWriter(fs::path final_dir) : final_dir_(std::move(final_dir)) {
  if (final_dir_.filename().empty()) final_dir_ = final_dir_.parent_path();
  const fs::path parent = final_dir_.has_parent_path() ? final_dir_.parent_path() : fs::path(".");
  fs::create_directories(parent);
  temp_dir_ = parent / HiddenSibling(final_dir_, ".partial");
  fs::remove_all(temp_dir_);
  fs::create_directories(temp_dir_);
}

RunDirectoryWriter::~RunDirectoryWriter() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_dir_, ec);
  }
}

void RunDirectoryWriter::Write(const std::string& name, const std::string& contents) {
  WriteFileAtomic(temp_dir_ / name, contents);
}

void RunDirectoryWriter::Commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_dir_)) {
    old = final_dir_.parent_path() / HiddenSibling(final_dir_, ".old");
    fs::remove_all(old);
    fs::rename(final_dir_, old, ec);
    if (ec) throw std::runtime_error("cannot move aside " + final_dir_.string() + ": " + ec.message());
  }
  fs::rename(temp_dir_, final_dir_, ec);
  if (ec) throw std::runtime_error("cannot create " + final_dir_.string() + ": " + ec.message());
  committed_ = true;
  if (!old.empty()) fs::remove_all(old);
}

}  // namespace canopy::experiments
