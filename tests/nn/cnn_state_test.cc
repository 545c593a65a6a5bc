// trajcast::nn::Cnn's state: checkpoints (Save, Load, corruption), determinism across seeds and
// threads, and the parameter layout the model file uses.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/nn/fixtures.h"
#include "toolchain/nn/cnn.h"

namespace trajcast::nn {
namespace {

using testing::RandomMatrix;
using testing::SmallConfig;

TEST_SUITE("nn.checkpoint") {
  Cnn TrainedModel() {
    Cnn cnn(SmallConfig({4, 6}, 4, {5}, 7, 3, Activation::kRelu), 21);
    const Matrix x = RandomMatrix(3, 14, 1);
    const Matrix t = RandomMatrix(3, 6, 2);
    for (int i = 0; i < 3; ++i) cnn.TrainStep(x, t, AdamOptions{});
    return cnn;
  }
  std::vector<float> Flat(std::vector<ParamView> views) {
    std::vector<float> out;
    for (const ParamView& v : views) out.insert(out.end(), v.data, v.data + v.size);
    return out;
  }

  TEST_CASE("Save then Load restores config, weights, Adam moments and step") {
    Cnn a = TrainedModel();
    std::stringstream s;
    a.Save(s);
    Cnn b = Cnn::Load(s);
    CHECK(b.config().filters == a.config().filters);
    CHECK(b.config().kernel == a.config().kernel);
    CHECK(b.config().dense == a.config().dense);
    CHECK(b.config().input_steps == a.config().input_steps);
    CHECK(b.config().output_steps == a.config().output_steps);
    CHECK(b.config().activation == a.config().activation);
    CHECK(b.adam_steps() == 3);
    CHECK(Flat(b.Parameters()) == Flat(a.Parameters()));
    // Identical next steps prove the Adam moments came back too.
    a.set_num_threads(1);
    b.set_num_threads(1);
    const Matrix x = RandomMatrix(3, 14, 3);
    const Matrix t = RandomMatrix(3, 6, 4);
    CHECK(a.TrainStep(x, t, AdamOptions{}) == b.TrainStep(x, t, AdamOptions{}));
    CHECK(Flat(b.Parameters()) == Flat(a.Parameters()));
  }

  TEST_CASE("Save then Load keeps the pool: flatten with and without conv layers") {
    for (const CnnConfig& config : {SmallConfig({4, 3}, 3, {5}, 6, 2, Activation::kRelu, Pool::kFlatten),
                                    SmallConfig({}, 3, {5}, 6, 2, Activation::kRelu, Pool::kFlatten)}) {
      Cnn a(config, 3);
      const Matrix x = RandomMatrix(3, 12, 1);
      a.TrainStep(x, RandomMatrix(3, 4, 2), AdamOptions{});
      std::stringstream s;
      a.Save(s);
      Cnn b = Cnn::Load(s);
      CHECK(b.config().pool == Pool::kFlatten);
      CHECK(b.config().filters == config.filters);
      CHECK(Flat(b.Parameters()) == Flat(a.Parameters()));
      CHECK(b.Forward(x) == a.Forward(x));
    }
  }

  TEST_CASE("a version-2 stream (before the pool field) loads as max pool") {
    Cnn a = TrainedModel();
    std::stringstream s;
    a.Save(s);
    std::string bytes = s.str();
    // v3 layout: magic, version, 2 filters (count + 2), kernel, 1 dense (count + 1), steps,
    // channels, outputs, activation, pool: the pool is u32 number 12 (from 0). Drop it, say version 2,
    // and re-sign with the stream's FNV-1a.
    const size_t pool_at = 12 * 4;
    uint32_t pool = 9;
    std::memcpy(&pool, &bytes[pool_at], 4);
    REQUIRE(pool == 0);
    bytes.erase(pool_at, 4);
    bytes[4] = 2;
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i + 8 < bytes.size(); ++i) h = (h ^ static_cast<unsigned char>(bytes[i])) * 0x100000001b3ULL;
    std::memcpy(&bytes[bytes.size() - 8], &h, 8);
    std::stringstream in(bytes);
    Cnn b = Cnn::Load(in);
    CHECK(b.config().pool == Pool::kMax);
    CHECK(Flat(b.Parameters()) == Flat(a.Parameters()));
    // A version-2 stream with no filters is corrupt (only flatten, version 3, may have none).
    std::string none = bytes;
    const uint32_t zero = 0;
    std::memcpy(&none[8], &zero, 4);
    std::stringstream in2(none);
    CHECK_THROWS_AS(Cnn::Load(in2), std::runtime_error);
  }

  TEST_CASE("Load reads exactly one checkpoint, so two can share a stream") {
    Cnn a = TrainedModel();
    Cnn c(SmallConfig({2}, 1, {}, 3, 1), 5);
    std::stringstream s;
    a.Save(s);
    c.Save(s);
    s << "tail";
    Cnn a2 = Cnn::Load(s);
    Cnn c2 = Cnn::Load(s);
    CHECK(Flat(a2.Parameters()) == Flat(a.Parameters()));
    CHECK(Flat(c2.Parameters()) == Flat(c.Parameters()));
    std::string tail;
    s >> tail;
    CHECK(tail == "tail");
  }

  TEST_CASE("a truncated checkpoint is rejected at every length") {
    std::stringstream s;
    TrainedModel().Save(s);
    const std::string bytes = s.str();
    for (size_t cut = 0; cut < bytes.size(); cut += (cut < 80 ? 1 : 97)) {
      std::stringstream in(bytes.substr(0, cut));
      INFO("cut at " << cut << " of " << bytes.size());
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
    std::stringstream last(bytes.substr(0, bytes.size() - 1));
    CHECK_THROWS_AS(Cnn::Load(last), std::runtime_error);
  }

  TEST_CASE("a corrupted checkpoint is rejected") {
    std::stringstream s;
    TrainedModel().Save(s);
    const std::string bytes = s.str();
    SUBCASE("a flipped bit in the weights") {
      std::string bad = bytes;
      bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x10);
      std::stringstream in(bad);
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
    SUBCASE("wrong magic") {
      std::string bad = bytes;
      bad[0] = 'X';
      std::stringstream in(bad);
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
    SUBCASE("unknown version") {
      std::string bad = bytes;
      bad[4] = 9;
      std::stringstream in(bad);
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
    SUBCASE("an unknown pool") {
      std::string bad = bytes;
      bad[12 * 4] = 7;
      std::stringstream in(bad);
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
    SUBCASE("an absurd layer width") {
      std::string bad = bytes;
      const uint32_t huge = 0x7fffffff;
      std::memcpy(&bad[12], &huge, 4);  // filters[0]
      std::stringstream in(bad);
      CHECK_THROWS_AS(Cnn::Load(in), std::runtime_error);
    }
  }
}

TEST_SUITE("nn.determinism") {
  TEST_CASE("the same seed gives the same initial weights and the same training run") {
    const CnnConfig config = SmallConfig({8, 16}, 3, {8}, 10, 5);
    Cnn a(config, 42), b(config, 42), c(config, 43);
    auto flat = [](Cnn& n) {
      std::vector<float> out;
      for (const ParamView& v : n.Parameters()) out.insert(out.end(), v.data, v.data + v.size);
      return out;
    };
    CHECK(flat(a) == flat(b));
    CHECK(flat(a) != flat(c));
    const Matrix x = RandomMatrix(3, 20, 1);
    const Matrix t = RandomMatrix(3, 10, 2);
    for (int i = 0; i < 5; ++i) {
      CHECK(a.TrainStep(x, t, AdamOptions{}) == b.TrainStep(x, t, AdamOptions{}));
    }
    CHECK(flat(a) == flat(b));
  }

  TEST_CASE("two models training at once on two threads match the same runs one after another") {
    // One of them gets the shared thread pool, the other falls back to serial chunks; the chunks
    // and so the sums are the same either way.
    const CnnConfig config = SmallConfig({16, 64, 128}, 3, {32}, 25, 25);
    auto run = [&](uint64_t seed) {
      Cnn net(config, seed);
      net.set_num_threads(2);
      const Matrix x = RandomMatrix(8, 50, seed + 1);
      const Matrix t = RandomMatrix(8, 50, seed + 2);
      for (int i = 0; i < 10; ++i) net.TrainStep(x, t, AdamOptions{});
      std::vector<float> out;
      for (const ParamView& v : net.Parameters()) out.insert(out.end(), v.data, v.data + v.size);
      return out;
    };
    std::vector<float> a, b;
    std::thread ta([&] { a = run(1); });
    std::thread tb([&] { b = run(2); });
    ta.join();
    tb.join();
    CHECK(a == run(1));
    CHECK(b == run(2));
  }

  TEST_CASE("initial weights follow PyTorch's default uniform(-1/sqrt(fan_in), 1/sqrt(fan_in))") {
    Cnn cnn(CnnConfig{}, 1);
    const std::vector<ParamView> params = cnn.Parameters();
    // fan_in per layer: conv in*kernel, dense in.
    const std::vector<double> fan_in{2 * 3,    24 * 3,  32 * 3, 64 * 3, 128 * 3, 256 * 3,
                                     512 * 3, 1024, 256,    128,    64};
    REQUIRE(params.size() == 2 * fan_in.size());
    for (size_t i = 0; i < params.size(); ++i) {
      const double bound = 1.0 / std::sqrt(fan_in[i / 2]);
      Eigen::Map<const Eigen::VectorXf> v(params[i].data, params[i].size);
      INFO(params[i].name);
      CHECK(v.cwiseAbs().maxCoeff() <= bound);
      if (v.size() >= 128) {
        // Uniform on [-b, b]: max near b, mean near 0, mean square near b^2 / 3.
        CHECK(v.cwiseAbs().maxCoeff() > 0.9 * bound);
        CHECK(std::abs(v.mean()) < 0.2 * bound);
        CHECK(v.squaredNorm() / static_cast<double>(v.size()) == doctest::Approx(bound * bound / 3).epsilon(0.25));
      }
    }
  }
}

TEST_SUITE("nn.layout") {
  TEST_CASE("Parameters and Gradients name every tensor in the model-file layout") {
    Cnn cnn(SmallConfig({4, 6}, 5, {7, 3}, 9, 2), 1);
    CHECK(cnn.num_parameters() ==
          (4 * 5 * 2 + 4) + (6 * 5 * 4 + 6) + (7 * 6 + 7) + (3 * 7 + 3) + (4 * 3 + 4));
    const std::vector<ParamView> p = cnn.Parameters();
    const std::vector<ParamView> g = cnn.Gradients();
    const std::vector<std::pair<std::string, size_t>> expected{
        {"conv0.weight", 4 * 5 * 2}, {"conv0.bias", 4}, {"conv1.weight", 6 * 5 * 4},
        {"conv1.bias", 6},           {"dense0.weight", 7 * 6}, {"dense0.bias", 7},
        {"dense1.weight", 3 * 7},    {"dense1.bias", 3},  {"head.weight", 4 * 3},
        {"head.bias", 4}};
    REQUIRE(p.size() == expected.size());
    REQUIRE(g.size() == expected.size());
    for (size_t i = 0; i < p.size(); ++i) {
      CHECK(p[i].name == expected[i].first);
      CHECK(p[i].size == expected[i].second);
      CHECK(g[i].name == p[i].name);
      CHECK(g[i].size == p[i].size);
      CHECK(g[i].data != p[i].data);
    }
  }

  TEST_CASE("a conv weight is indexed [out][kernel][in]") {
    // One filter, kernel 3, zero weights but a single tap: output = w * x[t + k - 1][c].
    Cnn cnn(SmallConfig({1}, 3, {}, 4, 1), 1);
    std::vector<ParamView> p = cnn.Parameters();
    std::fill(p[0].data, p[0].data + p[0].size, 0.0f);
    p[0].data[2 * 2 + 1] = 1.0f;  // out 0, tap k = 2 (x[t+1]), in channel 1 (y)
    p[1].data[0] = 0.0f;
    p[2].data[0] = 1.0f;  // head: out = pooled, twice
    p[2].data[1] = 1.0f;
    p[3].data[0] = p[3].data[1] = 0.0f;
    Matrix x(1, 8);
    x << 0, 1, 0, 7, 0, 3, 0, 5;  // y = 1, 7, 3, 5: max over t of y[t+1] (zero past the end) = 7
    const Matrix y = cnn.Forward(x);
    CHECK(y(0, 0) == 7.0f);
    CHECK(y(0, 1) == 7.0f);
  }

  TEST_CASE("ToNetworkSpec copies the weights in the schema's layer list") {
    Cnn cnn(SmallConfig({4, 6}, 4, {7}, 9, 3, Activation::kRelu), 1);
    const formats::NetworkSpec spec = cnn.ToNetworkSpec(5);
    CHECK(spec.first_step == 5);
    CHECK(spec.output_steps == 3);
    REQUIRE(spec.layers.size() == 5);
    CHECK(spec.layers[0].kind == formats::LayerKind::kConv1D);
    CHECK(spec.layers[1].kind == formats::LayerKind::kConv1D);
    CHECK(spec.layers[2].kind == formats::LayerKind::kGlobalMaxPool1D);
    CHECK(spec.layers[3].kind == formats::LayerKind::kDense);
    CHECK(spec.layers[4].kind == formats::LayerKind::kDense);
    CHECK(spec.layers[1].kernel_size == 4);
    CHECK(spec.layers[1].in == 4);
    CHECK(spec.layers[1].out == 6);
    CHECK(spec.layers[0].activation == formats::Activation::kRelu);
    CHECK(spec.layers[3].activation == formats::Activation::kRelu);
    CHECK(spec.layers[4].activation == formats::Activation::kLinear);
    const std::vector<ParamView> p = cnn.Parameters();
    const int layer_of[] = {0, 0, 1, 1, 3, 3, 4, 4};
    for (size_t i = 0; i < p.size(); ++i) {
      const formats::LayerSpec& l = spec.layers[layer_of[i]];
      const std::vector<float>& v = i % 2 == 0 ? l.weights : l.bias;
      INFO(p[i].name);
      CHECK(v == std::vector<float>(p[i].data, p[i].data + p[i].size));
    }
  }

  TEST_CASE("ToNetworkSpec of a flatten network emits Flatten and a dense layer of T*C inputs") {
    Cnn cnn(SmallConfig({4, 6}, 3, {7}, 9, 3, Activation::kRelu, Pool::kFlatten), 1);
    const formats::NetworkSpec spec = cnn.ToNetworkSpec(0);
    REQUIRE(spec.layers.size() == 5);
    CHECK(spec.layers[2].kind == formats::LayerKind::kFlatten);
    CHECK(spec.layers[2].weights.empty());
    CHECK(spec.layers[3].kind == formats::LayerKind::kDense);
    CHECK(spec.layers[3].in == 9 * 6);
    CHECK(spec.layers[3].out == 7);
    Cnn mlp(SmallConfig({}, 3, {}, 9, 3, Activation::kRelu, Pool::kFlatten), 1);
    const formats::NetworkSpec m = mlp.ToNetworkSpec(0);
    REQUIRE(m.layers.size() == 2);
    CHECK(m.layers[0].kind == formats::LayerKind::kFlatten);
    CHECK(m.layers[1].in == 9 * 2);
    CHECK(m.layers[1].out == 6);
    const std::vector<ParamView> p = cnn.Parameters();
    const int layer_of[] = {0, 0, 1, 1, 3, 3, 4, 4};
    for (size_t i = 0; i < p.size(); ++i) {
      const formats::LayerSpec& l = spec.layers[layer_of[i]];
      const std::vector<float>& v = i % 2 == 0 ? l.weights : l.bias;
      INFO(p[i].name);
      CHECK(v == std::vector<float>(p[i].data, p[i].data + p[i].size));
    }
  }
}

}  // namespace
}  // namespace trajcast::nn
