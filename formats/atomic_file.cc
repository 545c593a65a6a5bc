#include "formats/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace trajcast::formats {
namespace fs = std::filesystem;

namespace {

std::string TempNameFor(const std::string& target) {
  const fs::path p(target);
  std::random_device rd;
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(rd() % 1000000u);
  // ".name.tmp-PID-N.ext": hidden, beside the target (same filesystem, so rename is atomic).
  fs::path tmp = p.parent_path() / ("." + p.stem().string() + ".tmp-" + tag + p.extension().string());
  return tmp.string();
}

std::runtime_error Error(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

size_t RemoveStaleTemporaries(const std::string& dir) {
  std::error_code ec;
  size_t removed = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const size_t at = name.find(".tmp-");
    if (name.empty() || name[0] != '.' || at == std::string::npos || !e.is_regular_file(ec)) continue;
    const char* digits = name.c_str() + at + 5;
    char* end = nullptr;
    const long pid = std::strtol(digits, &end, 10);
    if (end == digits || *end != '-' || pid <= 0) continue;
    // Alive (or not ours to signal): keep. ESRCH: nobody will ever commit it.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

void WriteFileAtomically(const std::string& path, std::string_view bytes) {
  PendingFile pending(path);
  std::FILE* f = std::fopen(pending.temp_path().c_str(), "wb");
  if (!f) throw Error("cannot write", path);
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw Error("cannot write", path);
  pending.Commit();
}

PendingFile::PendingFile(std::string target) : target_(std::move(target)), temp_(TempNameFor(target_)) {
  const fs::path parent = fs::path(target_).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw std::runtime_error("cannot write '" + target_ + "': directory '" + parent.string() +
                             "' does not exist");
  }
}

PendingFile::~PendingFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void PendingFile::Commit() {
  if (!fs::exists(temp_)) {
    throw std::runtime_error("cannot write '" + target_ + "': nothing was written");
  }
  if (std::rename(temp_.c_str(), target_.c_str()) != 0) throw Error("cannot rename onto", target_);
  committed_ = true;
}

std::vector<uint8_t> ReadFileBytes(const std::string& path) {
  if (fs::is_directory(path)) throw std::runtime_error("cannot read '" + path + "': is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read", path);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read", path);
  return bytes;
}

void EnsureDirectory(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path)) {
    throw std::runtime_error("cannot create directory '" + path + "': " + ec.message());
  }
}

}  // namespace trajcast::formats
