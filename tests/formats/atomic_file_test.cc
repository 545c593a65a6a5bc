#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "formats/atomic_file.h"

namespace fs = std::filesystem;
using trajcast::formats::PendingFile;
using trajcast::formats::ReadFileBytes;
using trajcast::formats::WriteFileAtomically;

namespace {
fs::path FreshDir(const char* name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
size_t FilesIn(const fs::path& d) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}
}  // namespace

TEST_SUITE("formats.atomic_file") {
  TEST_CASE("a written file replaces the old one whole and leaves no temporary behind") {
    const fs::path d = FreshDir("trajcast_atomic_1");
    const std::string p = (d / "out.txt").string();
    WriteFileAtomically(p, std::string_view("old"));
    WriteFileAtomically(p, std::string_view("new contents"));
    const auto bytes = ReadFileBytes(p);
    CHECK(std::string(bytes.begin(), bytes.end()) == "new contents");
    CHECK(FilesIn(d) == 1);
  }

  TEST_CASE("a pending file that is never committed leaves the target untouched") {
    const fs::path d = FreshDir("trajcast_atomic_2");
    const std::string p = (d / "img.png").string();
    WriteFileAtomically(p, std::string_view("original"));
    {
      PendingFile pending(p);
      CHECK(fs::path(pending.temp_path()).extension() == ".png");
      std::ofstream(pending.temp_path()) << "half";
    }  // an error happened: no Commit
    const auto bytes = ReadFileBytes(p);
    CHECK(std::string(bytes.begin(), bytes.end()) == "original");
    CHECK(FilesIn(d) == 1);
  }

  TEST_CASE("writing into a missing directory names the directory") {
    try {
      WriteFileAtomically("/nonexistent_dir_for_trajcast/x.csv", std::string_view("x"));
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("directory '/nonexistent_dir_for_trajcast' does not exist") != std::string::npos);
    }
  }

  TEST_CASE("reading a missing file names it") {
    try {
      ReadFileBytes("/nonexistent_dir_for_trajcast/model.tcm");
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("'/nonexistent_dir_for_trajcast/model.tcm'") != std::string::npos);
    }
  }
}
