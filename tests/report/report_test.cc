// trajcast report and the review page: encoders against known vectors, "not run" for missing
// inputs (nothing invented), the paper's numbers beside ours, every image embedded, no external
// reference of any kind, and the review page's contents. The browser tests (tests/browser) render
// both pages in Chromium.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "toolchain/report/report.h"
#include "toolchain/report/report_internal.h"
#include "toolchain/report/review_page.h"
#include "toolchain/report/util.h"
#include "host/plot/plot.h"
#include "toolchain/train/methods.h"

namespace fs = std::filesystem;
using namespace trajcast::report;

namespace {

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("trajcast_report_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void Write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

std::string SmallPng() {
  trajcast::plot::Chart c;
  c.series.push_back({"a", {0, 1, 2}, {1, 3, 2}});
  const auto b = trajcast::plot::EncodePng(trajcast::plot::RenderChart(c, 120, 80));
  return std::string(b.begin(), b.end());
}

// Every src/href in the page is a data URI or an in-page anchor; no URL scheme anywhere else.
void CheckSelfContained(const std::string& html) {
  // A plain scan, not std::regex: libstdc++'s regex recurses once per character of a match, and a
  // data URI of a megabyte overflows the stack (it did under ASan).
  int n = 0;
  for (const char* name : {"src", "href"}) {
    const std::string key = std::string(name) + "=\"";
    for (size_t at = html.find(key); at != std::string::npos; at = html.find(key, at + 1)) {
      if (at > 0 && (std::isalnum(static_cast<unsigned char>(html[at - 1])) || html[at - 1] == '-')) continue;
      const size_t begin = at + key.size(), end = html.find('"', begin);
      REQUIRE(end != std::string::npos);
      const std::string v = html.substr(begin, std::min<size_t>(end - begin, 64));
      CHECK_MESSAGE((v.rfind("data:image/png;base64,", 0) == 0 || v.rfind("data:image/jpeg;base64,", 0) == 0 ||
                     v.rfind("#", 0) == 0),
                    v.substr(0, 60));
      ++n;
    }
  }
  CHECK(html.find("http://") == std::string::npos);
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("file://") == std::string::npos);
  CHECK(html.find("url(") == std::string::npos);
  CHECK(html.find("@import") == std::string::npos);
  (void)n;
}

const char* kReport = R"({"format":"trajcast-report","version":1,"tool_version":"0.1.0","created_utc":"x",
 "tracks":{"path":"/nonexistent/tracks.csv","sha256":"abc"},"settings":{"split":"sequence","epochs":3},
 "counts":{"tracks":10,"runs":10,"windows":9,"train":5,"val":2,"test":2,"skipped_failed_tracks":0},
 "blocks":["t25-30","t30-35","t35-40","t40-45","t45-50"],"alpha":25,"beta":50,"best_method":"kalman",
 "methods":{
  "kalman":{"mse":111.25,"ade":7.5,"fde":12.5,"per_step_rmse":[1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25],
            "block_mse":[10,20,30,40,50],"median_displacement":6,"p90_displacement":9,"windows":2},
  "cnn_independent":{"mse":222.5,"ade":9.5,"fde":15,"per_step_rmse":[1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25],
            "block_mse":[100,150,200,250,300],"block_mse_sum":1000.5,"median_displacement":6,"p90_displacement":9,"windows":2,
            "training":{"epochs_done":3,"seconds_total":1.5,"parameters_per_network":1234}}},
 "crossval":{"windows":72,"sequences":6,"resamples":2000,"interval":"95 % percentile, cluster bootstrap over sequences",
  "methods":{"kalman":{"mse":{"mean":100.5,"lo":90.0,"hi":110.0},"ade":{"mean":7.5,"lo":6.5,"hi":8.5},"fde":{"mean":12.5,"lo":11,"hi":14}},
   "cnn_joint":{"mse":{"mean":80.25,"lo":70,"hi":95},"ade":{"mean":6.0,"lo":5.0,"hi":7.0},"fde":{"mean":11,"lo":10,"hi":12},
    "minus_kalman":{"ade":{"mean":-1.5,"lo":-2.5,"hi":-0.5}},"ade_over_constant_velocity":{"mean":0.875,"lo":0.8,"hi":0.95}},
   "mean":{"mse":{"mean":500,"lo":400,"hi":600},"ade":{"mean":20,"lo":15,"hi":25},"fde":{"mean":30,"lo":25,"hi":35},
    "minus_kalman":{"ade":{"mean":12.5,"lo":null,"hi":null}}}}}})";

const char* kSim = R"({"frames":100,"forecasts":40,"vehicles_max":3,"deadline_us":50000,"deadline_misses":1,
 "degraded_forecasts":4,"latency_us":{"median":1000,"p99":3000,"p999":3500,"max":4000},
 "work_per_forecast":{"multiply_adds":51346736,"kernel_calls":12,"constant":true},"heap_allocations_after_init":0,
 "arena_bytes":206192,"ade":5.5,"fde":9.25,
 "timing":{"histogram":{"bin_edges_us":[0,1000,2000,3000,4000],"counts":[10,80,9,1]}}})";

}  // namespace

TEST_CASE("base64 and sha256 match the RFC and FIPS test vectors") {
  CHECK(Base64("") == "");
  CHECK(Base64("f") == "Zg==");
  CHECK(Base64("fo") == "Zm8=");
  CHECK(Base64("foo") == "Zm9v");
  CHECK(Base64("foobar") == "Zm9vYmFy");
  CHECK(Sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(Sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(Sha256Hex(std::string(1000, 'a')) == "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
  CHECK(HtmlEscape("<a href=\"x\">&'") == "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
}

TEST_CASE("a report from an empty folder says not run for every section and invents nothing") {
  const fs::path d = FreshDir("empty");
  ReportOptions o;
  o.inputs = {d.string()};
  o.out_html = (d / "out" / "report.html").string();
  fs::create_directories(d / "out");
  const ReportSummary s = WriteReport(o);
  CHECK(s.train_runs == 0);
  CHECK(s.figures == 0);
  CHECK(s.not_run.size() >= 10);
  const std::string html = ReadFileText(o.out_html);
  CHECK(html.find("not run: no training run") != std::string::npos);
  CHECK(html.find("not run: no firmware_sim report") != std::string::npos);
  CHECK(html.find("not run: no bootstrap scores") != std::string::npos);
  CHECK(html.find("data:image") == std::string::npos);
  CheckSelfContained(html);
  CHECK(fs::exists(d / "out" / "report.md"));
  fs::remove_all(d);
}

TEST_CASE("a report of a training run and a replay shows the paper's numbers beside ours with every image embedded") {
  const fs::path d = FreshDir("run");
  Write(d / "run" / "report.json", kReport);
  Write(d / "run" / "fig3_trajectory.png", SmallPng());
  Write(d / "sim_report.json", kSim);
  Write(d / "review1" / "scene1_w0.png", SmallPng());
  Write(d / "review1" / "scene1_w0_t0.png", SmallPng());
  Write(d / "tracks1.csv", "sequence,track_id,frame,cx,cy,w,h,failed\nscene1,0,0,10,20,5,5,1\nscene1,0,1,11,21,5,5,1\n");
  Write(d / "scene1" / "truth.csv", "sequence,track_id,frame,cx,cy,w,h\nscene1,0,0,10,20,5,5\n");
  Write(d / "scene1" / "scene.json", R"({"seed":1,"frames":2})");
  Write(d / "tracks1.scores.json", R"({"sequence":"scene1","tracks":1,"matched":1,"mean_centre_error_px":2.5,
    "median_track_error_px":1.5,"failure_test":{"tp":1,"fp":0,"fn":0,"tn":0,"precision":1.0,"recall":1.0},
    "mil_lost":{"tracks":0},"failure_checks":"kl,static",
    "combined":{"tp":1,"fp":3,"fn":0,"tn":0,"precision":0.25,"recall":1.0},
    "combinations":{"kl":{"tp":1,"fp":0,"fn":0,"tn":0},"static":{"tp":0,"fp":3,"fn":1,"tn":0},
                    "kl+static":{"tp":1,"fp":3,"fn":0,"tn":0}}})");
  Write(d / "model.inspect.txt", "model: joint, 12 layers <b>\n");
  Write(d / "commands.tsv", "trajcast synth --out scene1\t1.5\t0\n");
  ReportOptions o;
  o.inputs = {d.string()};
  o.out_html = (d / "report.html").string();
  const ReportSummary s = WriteReport(o);
  CHECK(s.train_runs == 1);
  CHECK(s.sims == 1);
  CHECK(s.scores == 1);
  CHECK(s.review_dirs == 1);
  CHECK(s.tracks_files == 1);  // the scene's truth.csv is not a bootstrap output
  const std::string html = ReadFileText(o.out_html);
  CheckSelfContained(html);
  // The paper's Table 2 and Table 1 numbers and the note on its sum.
  for (const std::string v : {"39516.815", "23511.61", "19600.36", "7259.255", "3393.64", "15181.55", "3036.31", "558.28", "6192.45"}) {
    CHECK_MESSAGE(html.find(v) != std::string::npos, v);
  }
  CHECK(html.find("SUM of its five block MSEs") != std::string::npos);
  // The per-check precision/recall table: static alone 0 of 3 flagged right, kl+static 1 of 4.
  CHECK(html.find("Each failure check alone") != std::string::npos);
  CHECK(html.find("<td>kl+static</td>") != std::string::npos);
  CHECK(html.find("<td>0.25</td>") != std::string::npos);
  // The glance and the per-scene table score the flags applied (kl,static combined), KL alone beside.
  CHECK(html.find("checks kl,static: tp 1, fp 3, fn 0, tn 0; precision 0.25, recall 1.00 (the paper") != std::string::npos);
  CHECK(html.find("KL test alone: tp 1, fp 0, fn 0, tn 0; precision 1.00, recall 1.00)") != std::string::npos);
  CHECK(html.find("<td>kl,static</td>") != std::string::npos);
  // Ours.
  CHECK(html.find("111.2") != std::string::npos);   // kalman MSE (111.25 at one decimal)
  CHECK(html.find("1000.5") != std::string::npos);  // the independent CNN's block sum
  CHECK(html.find("51,346,736") != std::string::npos);
  CHECK(html.find("206,192") != std::string::npos);
  // The cross-validation table with its intervals, and the verdict only where the paired interval
  // of the difference to Kalman excludes 0 (none without an interval).
  CHECK(html.find("<td>-1.50 [-2.50, -0.50]</td>") != std::string::npos);
  CHECK(html.find("<td>0.875 [0.800, 0.950]</td>") != std::string::npos);
  CHECK(html.find("<td>better</td>") != std::string::npos);
  CHECK(html.find("<td>no interval</td>") != std::string::npos);
  CHECK(html.find("72 windows from 6 sequence(s)") != std::string::npos);
  CHECK(html.find("&lt;b&gt;") != std::string::npos);  // inspect text escaped
  CHECK(html.find("trajcast synth --out scene1") != std::string::npos);
  // Fig. 1 sheet + strip, Fig. 2, Fig. 3, per-block, horizon, latency: each one embedded image.
  size_t images = 0;
  for (size_t p = html.find("<img"); p != std::string::npos; p = html.find("<img", p + 1)) ++images;
  CHECK(images == s.figures);
  CHECK(s.figures >= 7);
  // Markdown twin: same tables, images as links to files that exist.
  const std::string md = ReadFileText((d / "report.md").string());
  CHECK(md.find("| Joint CNN | 3393.64 |") != std::string::npos);
  const std::regex link(R"(!\[[^\]]*\]\(([^)]+)\))");
  size_t links = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), link); it != std::sregex_iterator(); ++it, ++links) {
    CHECK_MESSAGE(fs::exists(d / (*it)[1].str()), (*it)[1].str());
  }
  CHECK(links == s.figures);
  fs::remove_all(d);
}

// A run with every method of the method table and an ensemble's best member (a method the table
// does not name): each must appear in Table 2, the per-block chart and the horizon chart and table.
TEST_CASE("the report shows every method of a run in Table 2 and in its figures") {
  const fs::path d = FreshDir("every_method");
  nlohmann::json report = nlohmann::json::parse(kReport);
  nlohmann::json methods = nlohmann::json::object();
  std::vector<std::string> names;
  for (const auto& m : trajcast::train::Methods()) names.push_back(m.name);
  names.push_back("cnn_joint_best_member");
  double mse = 100;
  for (const auto& n : names) {
    nlohmann::json m = report["methods"]["kalman"];
    m["mse"] = mse += 1.5;
    methods[n] = m;
  }
  report["methods"] = methods;
  report["best_method"] = "mean";
  Write(d / "run" / "report.json", report.dump());
  ReportOptions o;
  o.inputs = {d.string()};
  o.out_html = (d / "report.html").string();
  WriteReport(o);
  const std::string md = ReadFileText((d / "report.md").string());
  const size_t table2 = md.find("Table 2"), cv = md.find("Cross-validation", table2);
  REQUIRE(table2 != std::string::npos);
  const std::string t2 = md.substr(table2, cv - table2);
  const size_t horizon = md.find("Error against horizon");
  REQUIRE(horizon != std::string::npos);
  const std::string steps = md.substr(horizon);
  namespace ri = trajcast::report::internal;
  std::vector<std::string> blocks, rmse;
  for (const auto& s : ri::BlocksChart(report).series) blocks.push_back(s.label);
  ri::Table step_table;
  for (const auto& s : ri::HorizonChart(report, &step_table).series) rmse.push_back(s.label);
  for (const auto& n : names) {
    CAPTURE(n);
    CHECK(t2.find("| " + ri::MethodLabel(n) + " |") != std::string::npos);
    CHECK(steps.find("| " + n + " |") != std::string::npos);
    CHECK(std::count(blocks.begin(), blocks.end(), n) == 1);
    CHECK(std::count(rmse.begin(), rmse.end(), n) == 1);
  }
  CHECK(step_table.rows.size() == names.size());
  // The paper's rows first, in its order: decision tree, last value, linear regression, mean.
  CHECK(t2.find("| Decision tree |") < t2.find("| Last value |"));
  CHECK(t2.find("| Mean |") < t2.find("| Joint CNN |"));
  CHECK(t2.find("| Joint CNN |") < t2.find("| Constant velocity (not in the paper) |"));
  fs::remove_all(d);
}

TEST_CASE("a --repeats run shows the summary over repeats, the per-sequence table and the small-test-set note") {
  const fs::path d = FreshDir("repeats");
  nlohmann::json report = nlohmann::json::parse(kReport);
  report["ranking"] = {{"rankable", false}, {"rule", "r"}, {"reason", "only 2 test windows from 1 sequence; ranking "
                                                                   "methods needs at least 30 windows from at least 3 sequences"}};
  report["crossval"]["ranking"] = report["ranking"];
  report["crossval"]["repeats"] = nlohmann::json::array({report["crossval"], report["crossval"]});
  report["crossval"]["summary_over_repeats"] = nlohmann::json::parse(R"({"repeats":2,"paper_repeats":1,"methods":{
    "cnn_joint":{"repeats":2,"ratio_to_cv_mean":0.9125,"ratio_to_cv_sd":0.0375,"median_window_ade_ratio":0.8875,
      "paired_vs_kalman":[{"mean":-1.25,"lo":-2.25,"hi":-0.25},{"mean":0.5,"lo":-0.75,"hi":1.75}],
      "paired_vs_linear_regression":[{"mean":-3.5,"lo":-4.5,"hi":-2.5},{"mean":-3.0,"lo":-4.0,"hi":-2.0}],
      "paired_vs_ridge_cv_residual":[{"mean":0.25,"lo":null,"hi":null}]},
    "kalman":{"repeats":2,"ratio_to_cv_mean":0.975,"ratio_to_cv_sd":null,"median_window_ade_ratio":0.95}}})");
  report["crossval"]["ridge_lambda"] = {{"values", {10.0, 1e12}}, {"fits", 10}, {"at_grid_edge", 3}, {"grid_extended", 4},
                                        {"methods", {"grouped_cv"}}};
  report["per_sequence"] = nlohmann::json::parse(R"({"sequences":["0001","0020"],"windows":[12,75],"methods":{
    "cnn_joint":{"ade":[4.125,9.375],"repeats":2},"kalman":{"ade":[5.0625,10.5],"repeats":2}}})");
  Write(d / "run" / "report.json", report.dump());
  ReportOptions o;
  o.inputs = {d.string()};
  o.out_html = (d / "report.html").string();
  WriteReport(o);
  const std::string html = ReadFileText((d / "report.html").string());
  CHECK(html.find("lowest MSE (too small to rank methods: only 2 test windows from 1 sequence") != std::string::npos);
  CHECK(html.find("joint CNN ADE / constant velocity 0.912 ± 0.037 over 2 repeat(s)") != std::string::npos);
  CHECK(html.find("Too small to rank methods: only 2 test windows") != std::string::npos);
  CHECK(html.find(": too small to rank methods (only 2 test windows from 1 sequence") != std::string::npos);  // Table 2
  CHECK(html.find("summary over 2 repeat(s)") != std::string::npos);
  CHECK(html.find("<td>-1.25 [-2.25, -0.25]; 0.50 [-0.75, 1.75]</td>") != std::string::npos);
  CHECK(html.find("<td>-3.50 [-4.50, -2.50]; -3.00 [-4.00, -2.00]</td>") != std::string::npos);
  CHECK(html.find("<td>0.25</td>") != std::string::npos);  // no interval: the mean alone
  CHECK(html.find("<td>0.912</td><td>0.037</td><td>0.887</td>") != std::string::npos);
  CHECK(html.find("<td>0020</td><td>75</td>") != std::string::npos);
  CHECK(html.find("<td>9.38</td>") != std::string::npos);
  CHECK(html.find("edge (a bound, not a choice) in 3.") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("the review page embeds every track's strip, shows the automatic flag and saves the review format") {
  const fs::path d = FreshDir("page");
  Write(d / "tracks.csv",
        "sequence,track_id,frame,cx,cy,w,h,failed,kl_positive,kl_negative\n"
        "clip,0,0,10,20,5,5,0,0.1,0.9\nclip,0,1,11,21,5,5,0,0.1,0.9\n"
        "clip,1,0,30,20,5,5,1,0.8,0.2\n"
        "clip,2,0,50,20,5,5,0,0.1,0.9\n");
  Write(d / "review" / "clip_w0_t0.png", SmallPng());  // older bootstraps wrote PNG strips
  // bootstrap writes JPEG strips now: embedded as image/jpeg (bytes start with the JPEG SOI marker).
  Write(d / "review" / "clip_w0_t2.jpg", std::string("\xff\xd8\xff\xe0\x00\x10JFIF\x00", 11));
  Write(d / "review" / "clip_w0_t2.txt", "not a strip");
  const ReviewPageStats s = WriteReviewPage((d / "tracks.csv").string(), (d / "review").string(), (d / "review.html").string());
  CHECK(s.tracks == 3);
  CHECK(s.with_strip == 2);
  CHECK(s.flagged == 1);
  const std::string html = ReadFileText((d / "review.html").string());
  CheckSelfContained(html);
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  CHECK(html.find("data:image/jpeg;base64,/9j/") != std::string::npos);
  CHECK(html.find("sequence,track_id,decision,label") != std::string::npos);
  CHECK(html.find("window.trajcastReview") != std::string::npos);
  // The embedded data is valid JSON with every track; the one without a strip has no image.
  const size_t a = html.find("<script type=\"application/json\" id=\"data\">");
  REQUIRE(a != std::string::npos);
  const size_t b = html.find("</script>", a);
  const auto j = nlohmann::json::parse(html.substr(a + 42, b - a - 42));
  CHECK(j["tracks"].size() == 3);
  CHECK(j["tracks"][1]["failed"] == true);
  CHECK_FALSE(j["tracks"][1].contains("img"));
  CHECK(j["tracks"][2]["img"].get<std::string>().rfind("data:image/jpeg;base64,", 0) == 0);
  fs::remove_all(d);
}
