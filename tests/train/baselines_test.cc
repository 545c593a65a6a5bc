// Each baseline against hand-computed values, and linear regression / the decision tree against
// scikit-learn on the same data (skipped with a message when /usr/bin/python3 has no sklearn).
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "toolchain/train/baselines.h"
#include "tests/support/sklearn.h"

namespace tt = trajcast::train;

namespace {

// [rows][2*steps] with x = x0 + vx t + ax t^2 / 2 (and y likewise).
tt::Matrix Quadratic(int rows, int steps, double ax, double ay, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5, 5);
  tt::Matrix m(rows, 2 * steps);
  for (int r = 0; r < rows; ++r) {
    const double x0 = 600 + 50 * u(rng), y0 = 180 + 10 * u(rng), vx = u(rng), vy = 0.3 * u(rng);
    for (int t = 0; t < steps; ++t) {
      m(r, 2 * t) = static_cast<float>(x0 + vx * t + 0.5 * ax * t * t);
      m(r, 2 * t + 1) = static_cast<float>(y0 + vy * t + 0.5 * ay * t * t);
    }
  }
  return m;
}

using trajcast::testing::HaveSklearn;
using trajcast::testing::ReadCsv;
using trajcast::testing::WriteCsv;

}  // namespace

TEST_SUITE("train.baselines") {
  TEST_CASE("mean and last value repeat the past mean and the last position") {
    tt::Matrix past(1, 6);
    past << 0, 10, 3, 13, 6, 16;
    const tt::Matrix m = tt::PredictMean(past, 2);
    CHECK(m(0, 0) == doctest::Approx(3));
    CHECK(m(0, 1) == doctest::Approx(13));
    CHECK(m(0, 2) == doctest::Approx(3));
    const tt::Matrix l = tt::PredictLastValue(past, 2);
    CHECK(l(0, 2) == 6);
    CHECK(l(0, 3) == 16);
  }

  TEST_CASE("constant velocity is exact on a straight line and constant acceleration on a parabola") {
    const tt::Matrix line = Quadratic(5, 50, 0, 0, 1);
    const tt::Matrix past = line.leftCols(50), future = line.rightCols(50);
    CHECK((tt::PredictConstantVelocity(past, 25) - future).cwiseAbs().maxCoeff() < 1e-3f);
    // Float inputs near 600 px: the second difference's rounding (~6e-5 px) grows by up to
    // k (k+1) / 2 = 325 at the horizon.
    CHECK((tt::PredictConstantAcceleration(past, 25) - future).cwiseAbs().maxCoeff() < 5e-2f);
    const tt::Matrix para = Quadratic(5, 50, 0.2, -0.1, 2);
    const tt::Matrix pp = para.leftCols(50), pf = para.rightCols(50);
    CHECK((tt::PredictConstantAcceleration(pp, 25) - pf).cwiseAbs().maxCoeff() < 5e-2f);
    // Constant velocity misses the curvature: at step k the error is a k (k+1) / 2 + a k / 2.
    const tt::Matrix cv = tt::PredictConstantVelocity(pp, 25);
    CHECK(std::fabs(pf(0, 0) - cv(0, 0)) == doctest::Approx(0.5 * 0.2 * (1 + 1)).epsilon(0.05));
  }

  TEST_CASE("the Kalman filter converges on noiseless constant velocity and fits the noise it sees") {
    const tt::Matrix line = Quadratic(40, 50, 0, 0, 3);
    const tt::KalmanParams p = tt::FitKalman(line);
    // No noise at all: the likelihood prefers the smallest noises on the grid.
    CHECK(p.r[0] <= 1e-3);
    const tt::Matrix f = tt::PredictKalman(p, line.leftCols(50), 25);
    CHECK((f - line.rightCols(50)).cwiseAbs().maxCoeff() < 1e-2f);
    // Even with a badly chosen (large) noise the filter stays exact on exact data.
    tt::KalmanParams loose;
    loose.q = {10, 10};
    loose.r = {100, 100};
    CHECK((tt::PredictKalman(loose, line.leftCols(50), 25) - line.rightCols(50)).cwiseAbs().maxCoeff() < 1e-2f);
    // Measurement noise of std 2 px on a constant-velocity track: r near 4.
    std::mt19937 rng(9);
    std::normal_distribution<float> n(0, 2);
    tt::Matrix noisy = Quadratic(200, 50, 0, 0, 4);
    for (Eigen::Index i = 0; i < noisy.size(); ++i) noisy.data()[i] += n(rng);
    const tt::KalmanParams fitted = tt::FitKalman(noisy);
    CHECK(fitted.r[0] > 2.5);
    CHECK(fitted.r[0] < 6.0);
    CHECK(fitted.q[0] < 0.05);
    // The fitted filter forecasts better than raw constant velocity on noisy data.
    tt::Matrix truth = Quadratic(200, 50, 0, 0, 4);
    const double kf = (tt::PredictKalman(fitted, noisy.leftCols(50), 25) - truth.rightCols(50)).squaredNorm();
    const double cv = (tt::PredictConstantVelocity(noisy.leftCols(50), 25) - truth.rightCols(50)).squaredNorm();
    CHECK(kf < 0.2 * cv);
  }

  TEST_CASE("linear regression recovers an exact affine map, also with a constant input column") {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0, 1);
    tt::MatrixD x(60, 5), w(5, 3);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = n(rng);
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = n(rng);
    x.col(4).setZero();  // as the last relative position
    w.row(4).setZero();
    tt::MatrixD y = x * w;
    y.col(1).array() += 7;
    tt::LinearRegression lr;
    lr.Fit(x, y);
    CHECK((lr.weights - w).cwiseAbs().maxCoeff() < 1e-9);
    CHECK(lr.bias[1] == doctest::Approx(7));
    CHECK((lr.Predict(x) - y).cwiseAbs().maxCoeff() < 1e-9);
  }

  TEST_CASE("the decision tree splits at midpoints and grows until its leaves are pure") {
    // One feature: 1, 2, 3, 10 with targets 0, 0, 1, 5. Best first split: <= 6.5 (SSE 2/3 + 0)
    // beats <= 2.5 (0 + 8) and <= 1.5.
    tt::Matrix x(4, 1);
    x << 1, 2, 3, 10;
    tt::MatrixD y(4, 1);
    y << 0, 0, 1, 5;
    tt::DecisionTree t;
    t.Fit(x, y);
    CHECK(t.nodes[0].feature == 0);
    CHECK(t.nodes[0].threshold == doctest::Approx(6.5));
    CHECK(t.leaves() == 3);  // {1,2} pure, {3}, {10}
    tt::Matrix q(3, 1);
    q << 1.9f, 2.6f, 100;
    const tt::MatrixD p = t.Predict(q);
    CHECK(p(0, 0) == 0);
    CHECK(p(1, 0) == 1);
    CHECK(p(2, 0) == 5);
    CHECK((t.Predict(x) - y).cwiseAbs().maxCoeff() == 0);
    // Identical inputs with different targets cannot be split: one leaf with their mean.
    tt::Matrix same(2, 1);
    same << 4, 4;
    tt::MatrixD ys(2, 2);
    ys << 1, 2, 3, 6;
    tt::DecisionTree s;
    s.Fit(same, ys);
    CHECK(s.leaves() == 1);
    CHECK(s.values(0, 1) == doctest::Approx(4));
  }

  TEST_CASE("the baseline set survives its JSON round trip") {
    const tt::Matrix data = Quadratic(30, 50, 0.05, 0.01, 6);
    tt::Baselines b;
    const tt::Matrix val = Quadratic(10, 50, 0.05, 0.01, 8);
    b.Fit(data.leftCols(50), data.rightCols(50), true, val.leftCols(50), val.rightCols(50));
    const tt::Baselines back = tt::Baselines::FromJson(b.ToJson());
    const tt::Matrix q = Quadratic(4, 50, 0.1, 0, 7).leftCols(50);
    for (const auto& name : tt::BaselineNames()) {
      CAPTURE(name);
      CHECK((b.Predict(name, q) - back.Predict(name, q)).cwiseAbs().maxCoeff() == 0);
    }
    nlohmann::json broken = b.ToJson();
    broken["decision_tree"]["nodes"][0][2] = 100000;
    CHECK_THROWS(tt::Baselines::FromJson(broken));
  }

  TEST_CASE("linear regression and the decision tree agree with scikit-learn on the same data") {
    if (!HaveSklearn()) {
      TRAJCAST_SKIP("sklearn", "/usr/bin/python3 has no sklearn (apt-get install python3-sklearn)");
    }
    std::mt19937 rng(11);
    std::normal_distribution<float> n(0, 1);
    tt::Matrix x(150, 8), xq(40, 8);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = n(rng);
    for (Eigen::Index i = 0; i < xq.size(); ++i) xq.data()[i] = n(rng);
    tt::MatrixD w(8, 4);
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = n(rng);
    tt::MatrixD y = x.cast<double>() * w;
    for (Eigen::Index r = 0; r < y.rows(); ++r) {
      y(r, 0) += std::sin(3.0 * x(r, 1)) + 0.3 * n(rng);
      y(r, 2) += x(r, 0) * x(r, 3);
    }
    const auto dir = std::filesystem::temp_directory_path() / ("trajcast_sklearn_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    WriteCsv((dir / "x.csv").string(), x.cast<double>());
    WriteCsv((dir / "xq.csv").string(), xq.cast<double>());
    WriteCsv((dir / "y.csv").string(), y);
    const std::string script =
        "import numpy as np, sys\n"
        "from sklearn.linear_model import LinearRegression\n"
        "from sklearn.tree import DecisionTreeRegressor\n"
        "d = sys.argv[1]\n"
        "x = np.loadtxt(d + '/x.csv', delimiter=',', ndmin=2); xq = np.loadtxt(d + '/xq.csv', delimiter=',', ndmin=2)\n"
        "y = np.loadtxt(d + '/y.csv', delimiter=',', ndmin=2)\n"
        "np.savetxt(d + '/lr.csv', LinearRegression().fit(x, y).predict(xq), delimiter=',', fmt='%.17g')\n"
        "t = DecisionTreeRegressor(random_state=0).fit(x, y)\n"
        "np.savetxt(d + '/tree.csv', t.predict(xq), delimiter=',', fmt='%.17g')\n"
        "np.savetxt(d + '/tree_train.csv', t.predict(x), delimiter=',', fmt='%.17g')\n"
        "open(d + '/leaves.txt', 'w').write(str(t.get_n_leaves()))\n"
        "t1 = DecisionTreeRegressor(random_state=0).fit(x[:, 1:2], y)\n"
        "np.savetxt(d + '/tree1.csv', t1.predict(xq[:, 1:2]), delimiter=',', fmt='%.17g')\n";
    std::ofstream((dir / "fit.py").string()) << script;
    const std::string cmd = "/usr/bin/python3 " + (dir / "fit.py").string() + " " + dir.string();
    REQUIRE(std::system(cmd.c_str()) == 0);

    tt::LinearRegression lr;
    lr.Fit(x.cast<double>(), y);
    const tt::MatrixD lr_ref = ReadCsv((dir / "lr.csv").string());
    CHECK((lr.Predict(xq.cast<double>()) - lr_ref).cwiseAbs().maxCoeff() < 1e-6);

    tt::DecisionTree tree;
    tree.Fit(x, y);
    std::ifstream leaves_in((dir / "leaves.txt").string());
    size_t sk_leaves = 0;
    leaves_in >> sk_leaves;
    CHECK(tree.leaves() == sk_leaves);
    // Training predictions: every leaf is pure, in both.
    CHECK((tree.Predict(x) - ReadCsv((dir / "tree_train.csv").string())).cwiseAbs().maxCoeff() < 1e-9);
    // New data: scikit-learn visits features in a random order, so among exactly tied splits (the
    // deep nodes with 2 samples have many) it may pick another feature; most forecasts coincide
    // and the errors are alike.
    const tt::MatrixD p = tree.Predict(xq), ref = ReadCsv((dir / "tree.csv").string());
    int same = 0;
    for (Eigen::Index r = 0; r < p.rows(); ++r) same += (p.row(r) - ref.row(r)).cwiseAbs().maxCoeff() < 1e-9 ? 1 : 0;
    MESSAGE("decision tree: " << same << " of " << p.rows() << " new-data forecasts identical to scikit-learn");
    // With a single feature there are no ties between features: every forecast must coincide.
    tt::DecisionTree one;
    one.Fit(x.col(1), y);
    CHECK((one.Predict(xq.col(1)) - ReadCsv((dir / "tree1.csv").string())).cwiseAbs().maxCoeff() < 1e-9);
    tt::MatrixD truth = xq.cast<double>() * w;
    const double ours = (p - truth).squaredNorm(), theirs = (ref - truth).squaredNorm();
    CHECK(ours == doctest::Approx(theirs).epsilon(0.25));
    std::filesystem::remove_all(dir);
  }
}
