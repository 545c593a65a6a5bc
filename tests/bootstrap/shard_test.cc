// Shards through the CLI: `trajcast bootstrap --frames A:B` on a `trajcast synth` scene, then
// `trajcast merge`. The shards of a video, concatenated, are the tracks of one whole run, byte for
// byte after sorting; merged, they are the whole run's file itself.
#include <doctest/doctest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

int Run(const std::string& args, std::string* err = nullptr) {
  const fs::path e = fs::temp_directory_path() / ("trajcast_shard_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(TRAJCAST_CLI_PATH) + " " + args + " > /dev/null 2> " + e.string();
  const int status = std::system(cmd.c_str());
  if (err != nullptr) {
    std::ifstream in(e);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  fs::remove(e);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Header first, then the data rows sorted.
std::vector<std::string> SortedRows(const std::string& text, std::string* header) {
  std::stringstream in(text);
  std::string line;
  std::getline(in, *header);
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  std::sort(rows.begin(), rows.end());
  return rows;
}

// One scene per case (each case runs in a process of its own).
struct Fixture {
  fs::path dir;
  std::string common;
  bool ok = false;
  Fixture() {
    dir = fs::temp_directory_path() / ("trajcast_shard_test_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const fs::path scene = dir / "scene";
    if (Run("synth --out " + scene.string() + " --seed 5 --frames 150 --width 480 --height 270 --vehicles 5") != 0) {
      return;
    }
    // Windows of 21 frames start at 0, 21, 42, ..., 126 (147 would not fit in 150 frames).
    common = " --video " + (scene / "video.mp4").string() + " --detector labels:" + (scene / "boxes.csv").string() +
             " --classes car,van,truck --alpha 10 --beta 20 --threads 1 --quiet";
    ok = true;
  }
  ~Fixture() { fs::remove_all(dir); }
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

}  // namespace

TEST_SUITE("bootstrap.shards") {
  TEST_CASE("the shards of a synthetic scene concatenated are the tracks of one run, byte for byte after sorting") {
    Fixture& f = Shared();
    REQUIRE(f.ok);
    REQUIRE(Run("bootstrap" + f.common + " --out " + (f.dir / "whole.csv").string()) == 0);
    // Range ends inside windows on purpose: a window belongs to the shard it starts in.
    const std::vector<std::string> ranges = {"0:30", "30:84", "84:100", "100:"};
    std::string header_whole, header;
    const std::vector<std::string> whole = SortedRows(Slurp(f.dir / "whole.csv"), &header_whole);
    REQUIRE(whole.size() > 100);  // the scene has vehicles in every window
    std::string concatenated;
    std::vector<std::string> shard_files;
    for (size_t i = 0; i < ranges.size(); ++i) {
      const fs::path out = f.dir / ("shard" + std::to_string(i) + ".csv");
      const fs::path prov = f.dir / ("shard" + std::to_string(i) + ".provenance.json");
      REQUIRE(Run("bootstrap" + f.common + " --frames " + ranges[i] + " --out " + out.string() + " --provenance " +
                  prov.string()) == 0);
      const std::string text = Slurp(out);
      std::string h;
      SortedRows(text, &h);
      CHECK(h == header_whole);
      concatenated += text.substr(text.find('\n') + 1);
      shard_files.push_back(out.string());
    }
    const std::vector<std::string> shards = SortedRows(header_whole + "\n" + concatenated, &header);
    CHECK(shards.size() == whole.size());
    CHECK(shards == whole);

    // Merged with provenance, the shards give the whole run's file itself (sorted by id).
    const fs::path merged = f.dir / "merged.csv";
    std::string all;
    for (auto it = shard_files.rbegin(); it != shard_files.rend(); ++it) all += " " + *it;  // any order
    REQUIRE(Run("merge --require-provenance --require-complete --out " + merged.string() + all) == 0);
    CHECK(Slurp(merged) == Slurp(f.dir / "whole.csv"));
    const nlohmann::json p = nlohmann::json::parse(Slurp(f.dir / "merged.provenance.json"));
    const nlohmann::json& seq = p["sequences"].begin().value();
    CHECK(seq["complete"] == true);
    CHECK(seq["shards"].size() == 4u);
    CHECK(seq["detector"].get<std::string>().rfind("labels:", 0) == 0);
    CHECK(p["sources"].size() == 4u);
  }

  TEST_CASE("merge refuses a shard given twice and, with --require-complete, a missing shard") {
    Fixture& f = Shared();
    REQUIRE(f.ok);
    const std::string a = (f.dir / "a.csv").string(), b = (f.dir / "b.csv").string();
    REQUIRE(Run("bootstrap" + f.common + " --frames 0:42 --out " + a + " --provenance " + (f.dir / "a.provenance.json").string()) == 0);
    REQUIRE(Run("bootstrap" + f.common + " --frames 63: --out " + b + " --provenance " + (f.dir / "b.provenance.json").string()) == 0);
    std::string err;
    CHECK(Run("merge --out " + (f.dir / "m.csv").string() + " " + a + " " + a, &err) == 1);
    CHECK(err.find("is also in") != std::string::npos);
    CHECK(Run("merge --require-complete --out " + (f.dir / "m.csv").string() + " " + a + " " + b, &err) == 1);
    CHECK(err.find("frames 42..63 are in no shard") != std::string::npos);
    CHECK_FALSE(fs::exists(f.dir / "m.csv"));
    // Without --require-complete the merge goes through and records the gap.
    CHECK(Run("merge --out " + (f.dir / "m.csv").string() + " " + a + " " + b) == 0);
    const nlohmann::json p = nlohmann::json::parse(Slurp(f.dir / "m.provenance.json"));
    CHECK(p["sequences"].begin().value()["complete"] == false);
  }

  TEST_CASE("a malformed --frames is a usage error") {
    Fixture& f = Shared();
    REQUIRE(f.ok);
    std::string err;
    for (const char* bad : {"10", "5:3", "a:b", "1:2:3", "-1:"}) {
      CAPTURE(bad);
      CHECK(Run("bootstrap" + f.common + " --frames " + bad + " --out " + (f.dir / "x.csv").string(), &err) == 2);
      CHECK(err.find("--frames") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(f.dir / "x.csv"));
  }
}
