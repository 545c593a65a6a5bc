// EvaluateOnnx: the graph run node by node in double precision on ONNX's own semantics (NCT
// layout, C-major flatten, numpy broadcasting), written from the operator definitions and not from
// the layer mapping of graph.cc, so the two check each other.
#include <algorithm>
#include <cmath>
#include <limits>

#include "toolchain/onnx/onnx.h"
#include "toolchain/onnx/proto.h"

namespace trajcast::onnx_io {
namespace {

using detail::Const;
using Tensor = detail::Const;  // dims + row-major doubles

// Elements of a tensor of these dims; refuses negative dims and tensors past 2^24 elements (the
// importer's graphs are far smaller; a hostile file must not exhaust memory).
size_t Count(const std::vector<int64_t>& dims) {
  size_t n = 1;
  for (int64_t d : dims) {
    if (d < 0 || d > (int64_t{1} << 24)) throw std::runtime_error("dimension " + std::to_string(d) + " out of range");
    n *= static_cast<size_t>(d);
    if (n > (size_t{1} << 24)) throw std::runtime_error("tensor of more than 2^24 elements");
  }
  return n;
}

// out = a (+) b with numpy broadcasting.
Tensor Broadcast(const Tensor& a, const Tensor& b, double (*op)(double, double)) {
  const size_t rank = std::max(a.dims.size(), b.dims.size());
  auto pad = [rank](std::vector<int64_t> d) {
    d.insert(d.begin(), rank - d.size(), 1);
    return d;
  };
  const std::vector<int64_t> da = pad(a.dims), db = pad(b.dims);
  Tensor out;
  for (size_t i = 0; i < rank; ++i) {
    if (da[i] != db[i] && da[i] != 1 && db[i] != 1) throw std::runtime_error("shapes do not broadcast");
    out.dims.push_back(std::max(da[i], db[i]));
  }
  if (Count(da) != a.data.size() || Count(db) != b.data.size()) throw std::runtime_error("tensor size does not match its shape");
  out.data.resize(Count(out.dims));
  std::vector<int64_t> idx(rank, 0);
  for (size_t k = 0; k < out.data.size(); ++k) {
    size_t ia = 0, ib = 0;
    for (size_t i = 0; i < rank; ++i) {
      ia = ia * da[i] + (da[i] == 1 ? 0 : idx[i]);
      ib = ib * db[i] + (db[i] == 1 ? 0 : idx[i]);
    }
    out.data[k] = op(a.data[ia], b.data[ib]);
    for (size_t i = rank; i-- > 0;) {
      if (++idx[i] < out.dims[i]) break;
      idx[i] = 0;
    }
  }
  return out;
}

Tensor Conv(const ::onnx::NodeProto& n, const Tensor& x, const Tensor& w, const Tensor* b) {
  if (x.dims.size() != 3 || w.dims.size() != 3) throw std::runtime_error("only 1-D Conv is evaluated");
  if (Count(x.dims) != x.data.size() || Count(w.dims) != w.data.size()) throw std::runtime_error("tensor size does not match its shape");
  const int64_t N = x.dims[0], C = x.dims[1], T = x.dims[2], O = w.dims[0], K = w.dims[2];
  const int64_t group = detail::IntAttr(n, "group", 1), cg = C / group;
  const std::vector<int64_t> st = detail::IntsAttr(n, "strides"), dl = detail::IntsAttr(n, "dilations");
  const int64_t s = st.empty() ? 1 : st[0], d = dl.empty() ? 1 : dl[0];
  if (s < 1 || s > T || d < 1 || d > T) throw std::runtime_error("Conv stride or dilation out of range");
  std::vector<int64_t> pads = detail::IntsAttr(n, "pads");
  const std::string ap = detail::StringAttr(n, "auto_pad", "NOTSET");
  if (pads.size() < 2) pads = {0, 0};
  if (ap == "SAME_UPPER" || ap == "SAME_LOWER") {
    const int64_t out_len = (T + s - 1) / s, total = std::max<int64_t>(0, (out_len - 1) * s + (K - 1) * d + 1 - T);
    pads = ap == "SAME_UPPER" ? std::vector<int64_t>{total / 2, total - total / 2} : std::vector<int64_t>{total - total / 2, total / 2};
  } else if (ap == "VALID") {
    pads = {0, 0};
  }
  if (group < 1 || C % group != 0 || s < 1 || d < 1 || d > T || K < 1 || K > T || pads[0] < 0 || pads[1] < 0 ||
      pads[0] > K || pads[1] > K) {
    throw std::runtime_error("Conv attributes out of range");
  }
  const int64_t L = (T + pads[0] + pads[1] - (K - 1) * d - 1) / s + 1;
  if (w.dims[1] != cg || O < 1 || O % group != 0 || L < 1 || (b && b->data.size() < static_cast<size_t>(O))) {
    throw std::runtime_error("Conv shapes do not match");
  }
  Tensor y{{N, O, L}, std::vector<double>(Count({N, O, L}))};
  for (int64_t b0 = 0; b0 < N; ++b0)
    for (int64_t o = 0; o < O; ++o) {
      const int64_t g = o / (O / group);
      for (int64_t t = 0; t < L; ++t) {
        double acc = b ? b->data[static_cast<size_t>(o)] : 0.0;
        for (int64_t c = 0; c < cg; ++c)
          for (int64_t k = 0; k < K; ++k) {
            const int64_t src = t * s + k * d - pads[0];
            if (src < 0 || src >= T) continue;
            acc += w.data[static_cast<size_t>((o * cg + c) * K + k)] * x.data[static_cast<size_t>((b0 * C + g * cg + c) * T + src)];
          }
        y.data[static_cast<size_t>((b0 * O + o) * L + t)] = acc;
      }
    }
  return y;
}

// Max over the trailing axis of [N, C, T] in windows (MaxPool 1-D), or over all of it.
Tensor MaxPool(const ::onnx::NodeProto& n, const Tensor& x, bool global) {
  if (x.dims.size() != 3 || Count(x.dims) != x.data.size()) throw std::runtime_error("only 1-D pools are evaluated");
  const int64_t N = x.dims[0], C = x.dims[1], T = x.dims[2];
  int64_t K = T, s = 1, d = 1, p0 = 0, p1 = 0;
  if (!global) {
    const std::vector<int64_t> ks = detail::IntsAttr(n, "kernel_shape"), st = detail::IntsAttr(n, "strides"),
                               dl = detail::IntsAttr(n, "dilations"), pd = detail::IntsAttr(n, "pads");
    if (ks.size() != 1) throw std::runtime_error("only 1-D MaxPool is evaluated");
    K = ks[0];
    s = st.empty() ? 1 : st[0];
    d = dl.empty() ? 1 : dl[0];
    if (pd.size() == 2) p0 = pd[0], p1 = pd[1];
  }
  if (K < 1 || K > T + 2 || s < 1 || d < 1 || d > T || p0 < 0 || p1 < 0 || p0 >= K || p1 >= K) {
    throw std::runtime_error("MaxPool attributes out of range");
  }
  const int64_t span = (K - 1) * d + 1, L = (T + p0 + p1 - span) / s + 1;
  if (L < 1) throw std::runtime_error("MaxPool longer than its input");
  Tensor y{{N, C, L}, std::vector<double>(Count({N, C, L}))};
  for (int64_t i = 0; i < N * C; ++i)
    for (int64_t t = 0; t < L; ++t) {
      double m = -std::numeric_limits<double>::infinity();
      for (int64_t k = 0; k < K; ++k) {
        const int64_t src = t * s + k * d - p0;
        if (src >= 0 && src < T) m = std::max(m, x.data[static_cast<size_t>(i * T + src)]);
      }
      y.data[static_cast<size_t>(i * L + t)] = m;
    }
  return y;
}

Tensor ReduceMax(const ::onnx::NodeProto& n, const Tensor& x) {
  std::vector<int64_t> axes = detail::IntsAttr(n, "axes");
  const int64_t r = static_cast<int64_t>(x.dims.size());
  if (Count(x.dims) != x.data.size()) throw std::runtime_error("tensor size does not match its shape");
  if (axes.empty())
    for (int64_t i = 0; i < r; ++i) axes.push_back(i);
  std::vector<bool> red(x.dims.size(), false);
  for (int64_t a : axes) {
    if (a < -r || a >= r) throw std::runtime_error("axis " + std::to_string(a) + " out of range");
    red[static_cast<size_t>(a < 0 ? a + r : a)] = true;
  }
  std::vector<int64_t> kept;
  for (size_t i = 0; i < x.dims.size(); ++i) kept.push_back(red[i] ? 1 : x.dims[i]);
  Tensor y{kept, std::vector<double>(Count(kept), -std::numeric_limits<double>::infinity())};
  std::vector<int64_t> idx(x.dims.size(), 0);
  for (size_t k = 0; k < x.data.size(); ++k) {
    size_t o = 0;
    for (size_t i = 0; i < idx.size(); ++i) o = o * kept[i] + (red[i] ? 0 : idx[i]);
    y.data[o] = std::max(y.data[o], x.data[k]);
    for (size_t i = idx.size(); i-- > 0;) {
      if (++idx[i] < x.dims[i]) break;
      idx[i] = 0;
    }
  }
  if (detail::IntAttr(n, "keepdims", 1) == 0) {
    y.dims.clear();
    for (size_t i = 0; i < kept.size(); ++i)
      if (!red[i]) y.dims.push_back(kept[i]);
  }
  return y;
}

Tensor Reshape(const Tensor& x, const Tensor& shape) {
  std::vector<int64_t> dims;
  int64_t known = 1, unknown = -1;
  for (size_t i = 0; i < shape.data.size() && i < 8; ++i) {
    const double v = shape.data[i];
    if (!(v >= -1 && v <= (1 << 24))) throw std::runtime_error("Reshape dimension out of range");
    int64_t d = static_cast<int64_t>(v);
    if (d == 0) d = x.dims.at(i);
    if (d == -1) {
      if (unknown >= 0) throw std::runtime_error("Reshape with two -1");
      unknown = static_cast<int64_t>(i);
    } else {
      known *= d;
      if (known == 0 || known > (1 << 24)) throw std::runtime_error("Reshape dimension out of range");
    }
    dims.push_back(d);
  }
  if (shape.data.size() > 8) throw std::runtime_error("Reshape to rank above 8");
  if (unknown >= 0) dims[static_cast<size_t>(unknown)] = static_cast<int64_t>(x.data.size()) / known;
  if (Count(dims) != x.data.size()) throw std::runtime_error("Reshape to a shape of another size");
  return Tensor{dims, x.data};
}

// y = alpha * A' B' + beta * C (A', B' transposed as told), A [M, K].
Tensor Gemm(const ::onnx::NodeProto& n, const Tensor& a, const Tensor& b, const Tensor* c) {
  const bool ta = detail::IntAttr(n, "transA", 0) != 0, tb = detail::IntAttr(n, "transB", 0) != 0;
  const double alpha = detail::FloatAttr(n, "alpha", 1.0f), beta = detail::FloatAttr(n, "beta", 1.0f);
  if (a.dims.size() != 2 || b.dims.size() != 2) throw std::runtime_error("Gemm needs matrices");
  const int64_t M = ta ? a.dims[1] : a.dims[0], K = ta ? a.dims[0] : a.dims[1], N = tb ? b.dims[0] : b.dims[1];
  if ((tb ? b.dims[1] : b.dims[0]) != K || Count(a.dims) != a.data.size() || Count(b.dims) != b.data.size()) {
    throw std::runtime_error("Gemm shapes do not match");
  }
  Tensor y{{M, N}, std::vector<double>(Count({M, N}))};
  for (int64_t i = 0; i < M; ++i)
    for (int64_t j = 0; j < N; ++j) {
      double acc = 0;
      for (int64_t k = 0; k < K; ++k)
        acc += a.data[static_cast<size_t>(ta ? k * M + i : i * K + k)] * b.data[static_cast<size_t>(tb ? j * K + k : k * N + j)];
      y.data[static_cast<size_t>(i * N + j)] = alpha * acc;
    }
  if (c == nullptr) return y;
  Tensor bc = *c;
  for (double& v : bc.data) v *= beta;
  return Broadcast(y, bc, [](double p, double q) { return p + q; });
}

// [..., M, K] x [K, N].
Tensor MatMul(const Tensor& a, const Tensor& b) {
  if (a.dims.empty() || b.dims.size() != 2 || a.dims.back() != b.dims[0] || b.dims[0] < 1 ||
      Count(a.dims) != a.data.size() || Count(b.dims) != b.data.size()) {
    throw std::runtime_error("MatMul shapes do not match");
  }
  const int64_t K = b.dims[0], N = b.dims[1], rows = static_cast<int64_t>(a.data.size()) / K;
  Tensor y{a.dims, std::vector<double>(Count({rows, N}))};
  y.dims.back() = N;
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < N; ++j) {
      double acc = 0;
      for (int64_t k = 0; k < K; ++k) acc += a.data[static_cast<size_t>(r * K + k)] * b.data[static_cast<size_t>(k * N + j)];
      y.data[static_cast<size_t>(r * N + j)] = acc;
    }
  return y;
}

// long: one branch per operator, each a few lines
Tensor Run(const ::onnx::NodeProto& n, const std::vector<const Tensor*>& in) {
  const std::string& op = n.op_type();
  auto arg = [&](size_t i) -> const Tensor& {
    if (i >= in.size() || in[i] == nullptr) throw std::runtime_error("missing input " + std::to_string(i));
    return *in[i];
  };
  auto opt = [&](size_t i) -> const Tensor* { return i < in.size() ? in[i] : nullptr; };
  if (op == "Identity" || op == "Dropout") return arg(0);
  if (op == "Relu") {
    Tensor y = arg(0);
    for (double& v : y.data) v = v < 0 ? 0.0 : v;
    return y;
  }
  if (op == "Conv") return Conv(n, arg(0), arg(1), opt(2));
  if (op == "MaxPool" || op == "GlobalMaxPool") return MaxPool(n, arg(0), op == "GlobalMaxPool");
  if (op == "ReduceMax") return ReduceMax(n, arg(0));
  if (op == "Flatten") {
    const Tensor& x = arg(0);
    int64_t axis = detail::IntAttr(n, "axis", 1);
    if (axis < 0) axis += static_cast<int64_t>(x.dims.size());
    if (axis < 0 || axis > static_cast<int64_t>(x.dims.size())) throw std::runtime_error("Flatten axis out of range");
    int64_t outer = 1;
    for (int64_t i = 0; i < axis; ++i) outer *= x.dims[static_cast<size_t>(i)];
    if (outer < 1 || Count(x.dims) != x.data.size()) throw std::runtime_error("Flatten of an empty tensor");
    return Tensor{{outer, static_cast<int64_t>(x.data.size()) / outer}, x.data};
  }
  if (op == "Reshape") return Reshape(arg(0), arg(1));
  if (op == "Squeeze") {
    Tensor y = arg(0);
    std::vector<int64_t> axes = detail::IntsAttr(n, "axes");
    if (opt(1)) for (double a : opt(1)->data) axes.push_back(detail::ToInt(a));
    const int64_t r = static_cast<int64_t>(y.dims.size());
    std::vector<int64_t> dims;
    for (int64_t i = 0; i < r; ++i) {
      const bool drop = axes.empty() ? y.dims[static_cast<size_t>(i)] == 1
                                     : std::count(axes.begin(), axes.end(), i) + std::count(axes.begin(), axes.end(), i - r) > 0;
      if (drop && y.dims[static_cast<size_t>(i)] != 1) throw std::runtime_error("Squeeze of an axis longer than 1");
      if (!drop) dims.push_back(y.dims[static_cast<size_t>(i)]);
    }
    y.dims = dims;
    return y;
  }
  if (op == "Gemm") return Gemm(n, arg(0), arg(1), opt(2));
  if (op == "MatMul") return MatMul(arg(0), arg(1));
  if (op == "Add") return Broadcast(arg(0), arg(1), [](double p, double q) { return p + q; });
  throw std::runtime_error("operator not evaluated");
}

}  // namespace

std::vector<std::vector<double>> EvaluateOnnx(const std::vector<uint8_t>& bytes, const std::vector<double>& input,
                                              size_t batch, size_t channels, size_t steps) {
  const std::string name = "ONNX evaluator";
  const ::onnx::ModelProto m = detail::LoadModel(bytes.data(), bytes.size(), name);
  const auto& g = m.graph();
  std::map<std::string, Tensor> values = detail::Constants(g, name);
  values[detail::GraphInput(g, name).name()] =
      Tensor{{static_cast<int64_t>(batch), static_cast<int64_t>(channels), static_cast<int64_t>(steps)}, input};
  if (input.size() != batch * channels * steps) throw std::runtime_error(name + ": input size does not match its shape");
  for (int i = 0; i < g.node_size(); ++i) {
    const auto& n = g.node(i);
    if (n.op_type() == "Constant" || n.output_size() == 0) continue;
    std::vector<const Tensor*> in;
    for (const std::string& s : n.input()) {
      auto it = values.find(s);
      in.push_back(s.empty() || it == values.end() ? nullptr : &it->second);
    }
    try {
      values[n.output(0)] = Run(n, in);
    } catch (const std::exception& e) {
      detail::Fail(name, detail::NodeLabel(n, i, detail::DefaultOpset(m)) + ": " + e.what());
    }
  }
  std::vector<std::vector<double>> out;
  for (const auto& o : g.output()) {
    auto it = values.find(o.name());
    if (it == values.end()) detail::Fail(name, "graph output '" + o.name() + "' was not computed");
    out.push_back(it->second.data);
  }
  return out;
}

}  // namespace trajcast::onnx_io
