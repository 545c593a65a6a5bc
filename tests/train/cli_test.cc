// The CLI's flag validation: clear messages, non-zero exits, nothing written.
#include <doctest/doctest.h>
#include <unistd.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;
  std::string err;
};

Result Run(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("trajcast_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(TRAJCAST_CLI_PATH) + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  fs::remove(err);
  return r;
}

}  // namespace

TEST_SUITE("train.cli") {
  TEST_CASE("train rejects bad flags with a message and exit code 2, writing nothing") {
    const fs::path dir = fs::temp_directory_path() / ("trajcast_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string tracks = (dir / "t.csv").string();
    std::ofstream(tracks) << "sequence,track_id,frame,cx,cy,w,h\na,1,0,1,2,3,4\n";
    const std::string out = (dir / "out").string();
    Result r = Run("train --tracks " + tracks + " --out " + out + " --alpha 50 --beta 50");
    CHECK(r.code == 2);
    CHECK(r.err.find("--alpha (50) must be less than --beta (50)") != std::string::npos);
    r = Run("train --tracks " + tracks + " --out " + out + " --strategy bogus");
    CHECK(r.code == 2);
    CHECK(r.err.find("unknown strategy 'bogus'") != std::string::npos);
    r = Run("train --tracks " + (dir / "missing.csv").string() + " --out " + out);
    CHECK(r.code == 2);
    CHECK(r.err.find("no such file") != std::string::npos);
    r = Run("train --tracks " + tracks + " --out " + out + " --config paper --batch 8");
    CHECK(r.code == 2);
    CHECK(r.err.find("--config paper") != std::string::npos);
    r = Run("train --tracks " + tracks + " --out " + out + " --split diagonal");
    CHECK(r.code == 2);
    r = Run("train --tracks " + tracks + " --out " + out + " --epochs 0");
    CHECK(r.code == 2);
    CHECK(r.err.find("--epochs") != std::string::npos);
    r = Run("train --tracks " + tracks + " --out " + out + " --repeats 3");
    CHECK(r.code == 2);
    CHECK(r.err.find("--repeats needs --folds K") != std::string::npos);
    r = Run("train --tracks " + tracks + " --out " + out + " --folds 5 --repeats 2 --paper-repeats 3");
    CHECK(r.code == 2);
    CHECK(r.err.find("--paper-repeats 3 exceeds --repeats 2") != std::string::npos);
    CHECK(!fs::exists(out));
    // Valid flags, but the data has no 50-frame run: a runtime failure (exit 1) naming the file.
    r = Run("train --tracks " + tracks + " --out " + out + " --no-progress");
    CHECK(r.code == 1);
    CHECK(r.err.find("t.csv") != std::string::npos);
    fs::remove_all(dir);
  }

  TEST_CASE("import, export, eval and inspect reject missing inputs") {
    CHECK(Run("import kitti --labels /nonexistent/dir --out /tmp/x.csv").code == 2);
    CHECK(Run("export --checkpoint /nonexistent.ckpt --out /tmp/x.tcm").code == 2);
    CHECK(Run("inspect /nonexistent.tcm").code == 2);
    CHECK(Run("eval --tracks /nonexistent.csv --run /tmp --out /tmp/x").code == 2);
    const fs::path junk = fs::temp_directory_path() / ("trajcast_junk_" + std::to_string(::getpid()) + ".tcm");
    std::ofstream(junk) << "not a model";
    const Result r = Run("inspect " + junk.string());
    CHECK(r.code == 1);
    CHECK(!r.err.empty());
    const Result e = Run("export --checkpoint " + junk.string() + " --out /tmp/never.tcm");
    CHECK(e.code == 1);
    CHECK(e.err.find("not a trajcast CNN checkpoint") != std::string::npos);
    fs::remove(junk);
  }
}
