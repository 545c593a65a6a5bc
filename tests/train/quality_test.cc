// The evaluation protocol and the stronger forecasters of issue #10: cluster-bootstrap intervals,
// folds by sequence, the validation motion check, the constant-velocity residual, ridge (against
// scikit-learn), smoothed extrapolation.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "toolchain/train/baselines.h"
#include "toolchain/train/dataset.h"
#include "toolchain/train/run_internal.h"
#include "toolchain/train/stats.h"
#include "toolchain/train/windows.h"
#include "tests/support/sklearn.h"

namespace tt = trajcast::train;

namespace {

tt::Matrix RandomPast(int rows, int steps, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, 1);
  tt::Matrix m(rows, 2 * steps);
  for (int r = 0; r < rows; ++r) {
    float x = 500 + 40 * n(rng), y = 200 + 10 * n(rng);
    const float vx = 3 * n(rng), vy = n(rng);
    for (int t = 0; t < steps; ++t) {
      x += vx + 0.3f * n(rng);
      y += vy + 0.1f * n(rng);
      m(r, 2 * t) = x;
      m(r, 2 * t + 1) = y;
    }
  }
  return m;
}

std::vector<tt::Window> Windows(int sequences, int per_sequence, uint32_t seed) {
  std::vector<tt::Window> out;
  std::mt19937 rng(seed);
  for (int s = 0; s < sequences; ++s) {
    const int n = per_sequence + (s % 3) * 2;
    const tt::Matrix m = RandomPast(n, 50, seed + static_cast<uint32_t>(s));
    for (int r = 0; r < n; ++r) {
      tt::Window w;
      w.sequence = "seq" + std::to_string(s);
      w.track_id = r;
      w.xy.assign(m.row(r).data(), m.row(r).data() + m.cols());
      out.push_back(w);
    }
  }
  return out;
}

using trajcast::testing::HaveSklearn;
using trajcast::testing::ReadCsv;
using trajcast::testing::WriteCsv;

}  // namespace

TEST_SUITE("train.stats") {
  TEST_CASE("per-window errors average to the pooled metrics") {
    const tt::Matrix truth = RandomPast(7, 5, 1), pred = RandomPast(7, 5, 2);
    const tt::WindowErrors e = tt::PerWindowErrors(pred, truth);
    double mse = 0;
    for (double v : e.mse) mse += v / 7;
    CHECK(mse == doctest::Approx((pred - truth).cast<double>().squaredNorm() / static_cast<double>(pred.size())));
    const double fde0 = std::hypot(static_cast<double>(pred(0, 8)) - truth(0, 8), static_cast<double>(pred(0, 9)) - truth(0, 9));
    CHECK(e.fde[0] == doctest::Approx(fde0));
  }

  TEST_CASE("the cluster bootstrap keeps the mean, brackets it, and pairs differences") {
    std::vector<std::string> cluster;
    std::vector<double> a, b;
    std::mt19937 rng(3);
    std::normal_distribution<double> n(10, 3);
    for (int i = 0; i < 200; ++i) {
      cluster.push_back("c" + std::to_string(i % 20));
      a.push_back(n(rng));
      b.push_back(a.back() + 1.5);  // b is a shifted by a constant: the paired difference is exact
    }
    const tt::ClusterBootstrap boot(cluster, 1000, 7);
    CHECK(boot.clusters() == 20);
    double mean = 0;
    for (double v : a) mean += v / 200;
    const tt::Interval m = boot.Mean(a);
    CHECK(m.mean == doctest::Approx(mean));
    CHECK(m.lo < m.mean);
    CHECK(m.hi > m.mean);
    const tt::Interval d = boot.Difference(b, a);
    CHECK(d.mean == doctest::Approx(1.5));
    CHECK(d.lo == doctest::Approx(1.5));
    CHECK(d.hi == doctest::Approx(1.5));
    // Unpaired, the same shift would hide inside the spread of either mean.
    CHECK(m.hi - m.lo > 0.5);
    std::vector<double> twice(a);
    for (double& v : twice) v *= 2;
    const tt::Interval r = boot.Ratio(a, twice);
    CHECK(r.lo == doctest::Approx(0.5));
    CHECK(r.hi == doctest::Approx(0.5));
    // Same seed, same intervals.
    const tt::ClusterBootstrap again(cluster, 1000, 7);
    CHECK(again.Mean(a).lo == m.lo);
  }

  TEST_CASE("resampling whole clusters widens the interval when windows of a cluster agree") {
    // 10 clusters of 20 identical values: 200 windows but only 10 independent ones.
    std::vector<std::string> grouped, single;
    std::vector<double> v;
    for (int c = 0; c < 10; ++c) {
      for (int i = 0; i < 20; ++i) {
        grouped.push_back("g" + std::to_string(c));
        single.push_back("w" + std::to_string(c * 20 + i));
        v.push_back(c);
      }
    }
    const tt::Interval g = tt::ClusterBootstrap(grouped, 2000, 1).Mean(v);
    const tt::Interval s = tt::ClusterBootstrap(single, 2000, 1).Mean(v);
    CHECK(g.hi - g.lo > 3 * (s.hi - s.lo));
  }

  TEST_CASE("windows of a single sequence get no interval and no verdict against Kalman") {
    // Resampling one cluster always redraws the same windows: a [m, m] "interval" would make any
    // difference look significant. The table says so instead (lo/hi null, no verdict).
    tt::Matrix truth = tt::Matrix::Zero(4, 4), near = truth, far = truth;
    near.array() += 1.0f;
    far.array() += 3.0f;
    const std::map<std::string, tt::Matrix> pred = {{"kalman", near}, {"cnn_joint", far}};
    std::ostringstream out;
    for (const std::vector<std::string>& cluster :
         {std::vector<std::string>(4, "only"), std::vector<std::string>{"a", "a", "b", "b"}}) {
      const auto table = tt::internal::IntervalTable(pred, truth, cluster, 200, 1);
      const auto& d = table.at("methods").at("cnn_joint").at("minus_kalman").at("ade");
      out.str("");
      tt::internal::PrintIntervalTable(table, out, "Test windows");
      if (cluster[0] == "only") {
        CHECK(table.at("sequences") == 1);
        CHECK(d.at("lo").is_null());
        CHECK(d.at("hi").is_null());
        CHECK(out.str().find("worse than Kalman") == std::string::npos);
        CHECK(out.str().find("from 1 sequence;") != std::string::npos);
      } else {
        CHECK(d.at("lo").get<double>() > 0);  // every window is 2 px * sqrt(2) worse: a verdict
        CHECK(out.str().find("worse than Kalman") != std::string::npos);
      }
    }
  }
}

TEST_SUITE("train.protocol") {
  TEST_CASE("folds hold every sequence once with about equal window counts") {
    const auto windows = Windows(14, 10, 5);
    const auto folds = tt::FoldSequences(windows, 5, 1);
    CHECK(folds.size() == 5);
    std::set<std::string> seen;
    std::map<std::string, size_t> count;
    for (const auto& w : windows) ++count[w.sequence];
    size_t lo = SIZE_MAX, hi = 0;
    for (const auto& f : folds) {
      size_t n = 0;
      for (const auto& s : f) {
        CHECK(seen.insert(s).second);
        n += count[s];
      }
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
    CHECK(seen.size() == 14);
    CHECK(hi - lo <= 14);  // at most one sequence's worth apart
    CHECK_THROWS(tt::FoldSequences(windows, 13, 1));
  }

  TEST_CASE("a fold split tests on its fold and never puts a sequence in two parts") {
    const auto windows = Windows(12, 10, 6);
    const auto folds = tt::FoldSequences(windows, 4, 2);
    tt::SplitOptions o;
    for (uint32_t k = 0; k < 4; ++k) {
      const tt::Split s = tt::FoldSplit(windows, folds, k, o);
      CHECK(s.test_sequences == folds[k]);
      std::set<std::string> parts[3];
      for (size_t i : s.train) parts[0].insert(windows[i].sequence);
      for (size_t i : s.val) parts[1].insert(windows[i].sequence);
      for (size_t i : s.test) parts[2].insert(windows[i].sequence);
      for (const auto& name : parts[0]) CHECK((parts[1].count(name) + parts[2].count(name)) == 0);
      for (const auto& name : parts[1]) CHECK(parts[2].count(name) == 0);
      CHECK(s.train.size() + s.val.size() + s.test.size() == windows.size());
      CHECK(std::isfinite(s.val_motion_ratio));
    }
  }

  TEST_CASE("validation is drawn from sequences that move like the training ones") {
    // Half of the sequences are parked cars (no motion): a validation part of only those would
    // have a constant-velocity error of zero.
    auto windows = Windows(12, 8, 9);
    for (auto& w : windows) {
      if ((w.sequence.back() - '0') % 2 == 0) {
        for (size_t t = 0; t < w.xy.size(); ++t) w.xy[t] = w.xy[t % 2];
      }
    }
    tt::SplitOptions o;
    o.val_fraction = 0.2;
    const tt::Split s = tt::SplitWindows(windows, o);
    CHECK(s.val_motion_ratio > 0.2);
    CHECK(s.val_motion_ratio < 5);
  }

  TEST_CASE("windows of listed sequences are picked in window order") {
    const auto windows = Windows(4, 3, 1);
    const auto idx = tt::WindowsOfSequences(windows, {"seq2", "seq0"});
    for (size_t i : idx) CHECK((windows[i].sequence == "seq0" || windows[i].sequence == "seq2"));
    CHECK(std::is_sorted(idx.begin(), idx.end()));
    CHECK(idx.size() == 3 + 3 + 4);
  }
}

TEST_SUITE("train.residual") {
  TEST_CASE("the constant-velocity residual normalises and denormalises back to the targets") {
    const tt::Matrix series = RandomPast(30, 50, 4);
    const tt::Matrix past = series.leftCols(50), future = series.rightCols(50);
    for (uint32_t span : {1u, 3u}) {
      CAPTURE(span);
      tt::ResidualBase base;
      base.constant_velocity = true;
      base.velocity_span = span;
      const auto n = tt::FitNormalization(true, past, future, base, true);
      CHECK(n.output_std[0] == n.output_std[1]);
      const tt::Matrix t = tt::NormalizeTargets(n, past, future, base);
      CHECK((tt::DenormalizeOutputs(n, past, t, base) - future).cwiseAbs().maxCoeff() < 1e-3f);
      // A block starting at step 10 of the horizon uses the same base at its own steps.
      const tt::Matrix t10 = tt::NormalizeTargets(n, past, future.middleCols(20, 10), base, 10);
      CHECK((t10 - t.middleCols(20, 10)).cwiseAbs().maxCoeff() < 1e-4f);
      // The runtime's formula: out = (p' - mean) / std with p' = p_last + (s+1) v + residual.
      const tt::Matrix zero = tt::Matrix::Constant(2, 50, 0.0f);
      const tt::Matrix p = tt::DenormalizeOutputs(n, past.topRows(2), zero, base);
      for (int c = 0; c < 2; ++c) {
        const float last = past(1, 48 + c), v = (last - past(1, 48 + c - 2 * static_cast<int>(span))) / span;
        CHECK(p(1, 2 * 4 + c) == doctest::Approx(last + 5 * v + n.output_mean[c]).epsilon(1e-5));
      }
    }
  }
}

TEST_SUITE("train.strong_baselines") {
  TEST_CASE("smoothed extrapolation reduces to constant velocity and acceleration and is exact on a parabola") {
    tt::Matrix past(3, 50);
    for (int r = 0; r < 3; ++r) {
      for (int t = 0; t < 25; ++t) {
        past(r, 2 * t) = static_cast<float>(100 + 2.0 * t + 0.05 * r * t * t);
        past(r, 2 * t + 1) = static_cast<float>(50 - 0.5 * t + 0.02 * t * t);
      }
    }
    CHECK((tt::PredictPolynomial(past, 25, 1, 2) - tt::PredictConstantVelocity(past, 25)).cwiseAbs().maxCoeff() < 1e-3f);
    CHECK((tt::PredictPolynomial(past, 25, 2, 3) - tt::PredictConstantAcceleration(past, 25)).cwiseAbs().maxCoeff() < 2e-2f);
    const tt::Matrix p = tt::PredictPolynomial(past, 25, 2, 20);
    for (int k = 0; k < 25; ++k) {
      const double t = 25 + k;
      CHECK(p(2, 2 * k) == doctest::Approx(100 + 2.0 * t + 0.1 * t * t).epsilon(1e-4));
    }
    CHECK_THROWS(tt::PredictPolynomial(past, 25, 2, 2));
  }

  TEST_CASE("ridge regression agrees with scikit-learn's Ridge on the same data and penalty") {
    if (!HaveSklearn()) {
      TRAJCAST_SKIP("sklearn", "/usr/bin/python3 has no sklearn (apt-get install python3-sklearn)");
    }
    std::mt19937 rng(12);
    std::normal_distribution<double> n(0, 1);
    tt::MatrixD x(120, 10), xq(30, 10), w(10, 3);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = n(rng) + 3;
    for (Eigen::Index i = 0; i < xq.size(); ++i) xq.data()[i] = n(rng) + 3;
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = n(rng);
    tt::MatrixD y = x * w;
    for (Eigen::Index i = 0; i < y.size(); ++i) y.data()[i] += 0.5 * n(rng) + 7;
    const auto dir = std::filesystem::temp_directory_path() / ("trajcast_ridge_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    WriteCsv((dir / "x.csv").string(), x);
    WriteCsv((dir / "xq.csv").string(), xq);
    WriteCsv((dir / "y.csv").string(), y);
    const std::string script =
        "import numpy as np, sys\n"
        "from sklearn.linear_model import Ridge\n"
        "d = sys.argv[1]\n"
        "x = np.loadtxt(d + '/x.csv', delimiter=','); xq = np.loadtxt(d + '/xq.csv', delimiter=',')\n"
        "y = np.loadtxt(d + '/y.csv', delimiter=',')\n"
        "for a in (0.1, 30.0, 1e4):\n"
        "    np.savetxt(d + '/r%g.csv' % a, Ridge(alpha=a).fit(x, y).predict(xq), delimiter=',', fmt='%.17g')\n";
    std::ofstream((dir / "fit.py").string()) << script;
    REQUIRE(std::system(("/usr/bin/python3 " + (dir / "fit.py").string() + " " + dir.string()).c_str()) == 0);
    for (double a : {0.1, 30.0, 1e4}) {
      CAPTURE(a);
      tt::RidgeRegression r;
      r.Fit(x, y, a);
      std::ostringstream name;
      name << "r" << a << ".csv";
      const tt::MatrixD ref = ReadCsv((dir / name.str()).string());
      CHECK((r.Predict(xq) - ref).cwiseAbs().maxCoeff() < 1e-7);
    }
    std::filesystem::remove_all(dir);
  }

  TEST_CASE("ridge on the constant-velocity residual picks its penalty on validation and beats constant velocity on noisy tracks") {
    const tt::Matrix tr = RandomPast(400, 50, 21), va = RandomPast(100, 50, 22), te = RandomPast(200, 50, 23);
    tt::Baselines b;
    b.Fit(tr.leftCols(50), tr.rightCols(50), true, va.leftCols(50), va.rightCols(50));
    CHECK(b.ridge.lambda > 0);
    auto mse = [&](const std::string& name) {
      return (b.Predict(name, te.leftCols(50)) - te.rightCols(50)).cast<double>().squaredNorm();
    };
    // Noisy steps: the last difference is a poor velocity, a fit over many steps a good one.
    CHECK(mse("ridge_cv_residual") < 0.8 * mse("constant_velocity"));
    CHECK(mse("smoothed_cv") < 0.8 * mse("constant_velocity"));
    CHECK(b.smoothed_cv_span > 2);
  }
}
