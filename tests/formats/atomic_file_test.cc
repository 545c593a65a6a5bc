#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "formats/atomic_file.h"

namespace fs = std::filesystem;
using trajcast::formats::PendingFile;
using trajcast::formats::ReadFileBytes;
using trajcast::formats::RemoveStaleTemporaries;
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
  TEST_CASE("temporaries of a killed writer are removed, a live writer's and other files are kept") {
    const fs::path d = FreshDir("trajcast_atomic_stale");
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    REQUIRE(child > 0);
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);  // reaped: its PID names no process now
    auto touch = [&](const std::string& name) { std::ofstream(d / name) << "x"; };
    touch(".model.tmp-" + std::to_string(child) + "-42.ckpt");    // the dead writer's: goes
    touch(".model.tmp-" + std::to_string(::getpid()) + "-7.ckpt");  // ours, still writing: stays
    touch("model.ckpt");                                             // a real output: stays
    touch(".notes.tmp-abc.txt");                                     // not the writer's pattern
    CHECK(RemoveStaleTemporaries(d.string()) == 1);
    CHECK(!fs::exists(d / (".model.tmp-" + std::to_string(child) + "-42.ckpt")));
    CHECK(FilesIn(d) == 3);
    CHECK(RemoveStaleTemporaries((d / "missing").string()) == 0);
  }
}
