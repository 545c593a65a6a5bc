#include "toolchain/onnx/meta.h"

#include <cmath>
#include <set>
#include <stdexcept>

namespace trajcast::onnx_io::detail {
namespace {

using Json = nlohmann::json;

const char* const kKeys[] = {
    "trajcast.alpha", "trajcast.beta", "trajcast.strategy", "trajcast.input_features", "trajcast.relative_to_last",
    "trajcast.input_mean", "trajcast.input_std", "trajcast.output_mean", "trajcast.output_std",
    "trajcast.residual_base", "trajcast.velocity_span", "trajcast.ensemble_size", "trajcast.layer_batch",
    "trajcast.provenance.method", "trajcast.provenance.training_data_sha256", "trajcast.provenance.settings_json",
    "trajcast.provenance.tool_version", "trajcast.provenance.created_utc", "trajcast.provenance.metrics"};

// JSON text of a value for messages and metadata_props; bytes that are not UTF-8 (a hostile or
// broken file's strings) are replaced rather than thrown on.
std::string Show(const Json& v) { return v.dump(-1, ' ', false, Json::error_handler_t::replace); }

// A metadata_props value: JSON text, or a bare word (joint, x,y) as a string.
Json ParseValue(const std::string& text) {
  Json j = Json::parse(text, nullptr, false);
  return j.is_discarded() ? Json(text) : j;
}

class Keys {
 public:
  Keys(const std::vector<std::pair<std::string, std::string>>& props, const Json* meta, const std::string& name)
      : name_(name) {
    const std::set<std::string> known(std::begin(kKeys), std::end(kKeys));
    auto check_known = [&](const std::string& k, const char* where) {
      if (k.rfind("trajcast.", 0) == 0 && !known.count(k)) Bad(k, std::string("unknown key (in ") + where + "; docs/ONNX.md lists the keys)");
    };
    for (const auto& [k, v] : props) {
      check_known(k, "metadata_props");
      if (k.rfind("trajcast.", 0) == 0) values_[k] = ParseValue(v);
    }
    if (meta == nullptr) return;
    if (!meta->is_object()) throw std::runtime_error(name + ": --meta must hold a JSON object of trajcast.* keys");
    for (const auto& [k, v] : meta->items()) {
      if (k.rfind("trajcast.", 0) != 0) Bad(k, "unknown key in --meta (every key starts with trajcast.)");
      check_known(k, "--meta");
      auto it = values_.find(k);
      if (it != values_.end() && it->second != v && !(v.is_string() && ParseValue(v.get<std::string>()) == it->second)) {
        Bad(k, "contradictory values: " + Show(it->second) + " in metadata_props, " + Show(v) + " in --meta");
      }
      values_[k] = v;
    }
  }

  bool Has(const std::string& k) const { return values_.count(k) > 0; }
  const Json& Get(const std::string& k) const {
    auto it = values_.find(k);
    if (it == values_.end()) Bad(k, "missing (give it in metadata_props or --meta; docs/ONNX.md)");
    return it->second;
  }
  uint32_t UInt(const std::string& k) const {
    const Json& v = Get(k);
    if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > 100000) Bad(k, "must be a non-negative integer, not " + Show(v));
    return v.get<uint32_t>();
  }
  std::string String(const std::string& k) const {
    const Json& v = Get(k);
    if (!v.is_string()) Bad(k, "must be a string, not " + Show(v));
    return v.get<std::string>();
  }
  bool Bool(const std::string& k) const {
    const Json& v = Get(k);
    if (!v.is_boolean()) Bad(k, "must be true or false, not " + Show(v));
    return v.get<bool>();
  }
  std::vector<float> Floats(const std::string& k, size_t n) const {
    const Json& v = Get(k);
    if (!v.is_array() || v.size() != n) Bad(k, "must be a list of " + std::to_string(n) + " numbers, not " + Show(v));
    std::vector<float> out;
    for (const Json& x : v) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) Bad(k, "must hold finite numbers, not " + Show(v));
      out.push_back(x.get<float>());
    }
    return out;
  }
  [[noreturn]] void Bad(const std::string& k, const std::string& why) const {
    throw std::runtime_error(name_ + ": metadata key '" + k + "': " + why);
  }

 private:
  std::string name_;
  std::map<std::string, Json> values_;
};

std::vector<formats::InputFeature> ParseFeatures(const Keys& keys) {
  const char* k = "trajcast.input_features";
  const Json& v = keys.Get(k);
  std::string text = v.is_array() ? "" : v.is_string() ? v.get<std::string>() : "?";
  if (v.is_array()) {
    for (const Json& x : v) text += (text.empty() ? "" : ",") + (x.is_string() ? x.get<std::string>() : "?");
  }
  if (text == "x,y") return {formats::InputFeature::kX, formats::InputFeature::kY};
  if (text == "x,y,w,h") return formats::BoxInputFeatures();
  keys.Bad(k, "must be \"x,y\" or \"x,y,w,h\" (the channel order of the input tensor), not " + Show(v));
}

}  // namespace

formats::ModelSpec ReadMetadata(const std::vector<std::pair<std::string, std::string>>& props, const Json* meta,
                                const std::string& name) {
  const Keys keys(props, meta, name);
  formats::ModelSpec s;
  s.alpha = keys.UInt("trajcast.alpha");
  s.beta = keys.UInt("trajcast.beta");
  if (s.alpha < 2 || s.beta <= s.alpha) keys.Bad("trajcast.beta", "must exceed trajcast.alpha (" + std::to_string(s.alpha) + " >= 2), not " + std::to_string(s.beta));
  const std::string strategy = keys.String("trajcast.strategy");
  try {
    s.strategy = formats::ParseStrategy(strategy);
  } catch (const std::exception& e) {
    keys.Bad("trajcast.strategy", e.what());
  }
  s.input_features = ParseFeatures(keys);
  const size_t c = s.input_features.size();
  auto& n = s.normalization;
  n.relative_to_last = keys.Bool("trajcast.relative_to_last");
  n.input_mean = keys.Floats("trajcast.input_mean", c);
  n.input_std = keys.Floats("trajcast.input_std", c);
  const std::vector<float> om = keys.Floats("trajcast.output_mean", 2), os = keys.Floats("trajcast.output_std", 2);
  n.output_mean = {om[0], om[1]};
  n.output_std = {os[0], os[1]};
  for (const char* k : {"trajcast.input_std", "trajcast.output_std"}) {
    for (float v : keys.Floats(k, std::string(k) == "trajcast.input_std" ? c : 2))
      if (!(v > 0)) keys.Bad(k, "every entry must be > 0");
  }
  const std::string base = keys.Has("trajcast.residual_base") ? keys.String("trajcast.residual_base") : "none";
  if (base == "constant_velocity") {
    n.residual_base = formats::ResidualBase::kConstantVelocity;
    n.velocity_span = keys.UInt("trajcast.velocity_span");
    if (n.velocity_span < 1 || n.velocity_span >= s.alpha) keys.Bad("trajcast.velocity_span", "must be in [1, alpha - 1]");
  } else if (base != "none") {
    keys.Bad("trajcast.residual_base", "must be \"none\" or \"constant_velocity\", not \"" + base + "\"");
  } else if (keys.Has("trajcast.velocity_span")) {
    keys.Bad("trajcast.velocity_span", "given, but trajcast.residual_base is \"none\"");
  }
  s.ensemble_size = keys.Has("trajcast.ensemble_size") ? keys.UInt("trajcast.ensemble_size") : 1;
  if (s.ensemble_size < 1) keys.Bad("trajcast.ensemble_size", "must be at least 1");
  s.layer_batch = keys.Has("trajcast.layer_batch") ? keys.UInt("trajcast.layer_batch") : 0;
  auto& p = s.provenance;
  auto opt = [&](const char* k, std::string* out) {
    if (keys.Has(k)) *out = keys.String(k);
  };
  opt("trajcast.provenance.method", &p.method);
  opt("trajcast.provenance.training_data_sha256", &p.training_data_sha256);
  opt("trajcast.provenance.settings_json", &p.settings_json);
  opt("trajcast.provenance.tool_version", &p.tool_version);
  opt("trajcast.provenance.created_utc", &p.created_utc);
  if (keys.Has("trajcast.provenance.metrics")) {
    const Json& m = keys.Get("trajcast.provenance.metrics");
    if (!m.is_object()) keys.Bad("trajcast.provenance.metrics", "must be a JSON object of name: number");
    for (const auto& [k, v] : m.items()) {
      if (!v.is_number()) keys.Bad("trajcast.provenance.metrics", "'" + k + "' is not a number");
      p.metrics.emplace_back(k, v.get<double>());
    }
  }
  return s;
}

std::vector<std::pair<std::string, std::string>> WriteMetadata(const formats::ModelSpec& s) {
  const auto& n = s.normalization;
  std::vector<std::pair<std::string, std::string>> kv;
  // A string is written bare unless it would read back as another JSON value (a hash of digits).
  auto put = [&](const char* k, const Json& v) {
    const bool bare = v.is_string() && ParseValue(v.get<std::string>()) == v;
    kv.emplace_back(k, bare ? v.get<std::string>() : Show(v));
  };
  put("trajcast.alpha", s.alpha);
  put("trajcast.beta", s.beta);
  put("trajcast.strategy", formats::StrategyName(s.strategy));
  put("trajcast.input_features", s.input_features.size() == 4 ? "x,y,w,h" : "x,y");
  put("trajcast.relative_to_last", n.relative_to_last);
  put("trajcast.input_mean", n.input_mean);
  put("trajcast.input_std", n.input_std);
  put("trajcast.output_mean", n.output_mean);
  put("trajcast.output_std", n.output_std);
  const bool cv = n.residual_base == formats::ResidualBase::kConstantVelocity;
  put("trajcast.residual_base", cv ? "constant_velocity" : "none");
  if (cv) put("trajcast.velocity_span", n.velocity_span);
  if (s.ensemble_size > 1) put("trajcast.ensemble_size", s.ensemble_size);
  if (s.layer_batch > 1) put("trajcast.layer_batch", s.layer_batch);
  const auto& p = s.provenance;
  if (!p.method.empty()) put("trajcast.provenance.method", p.method);
  if (!p.training_data_sha256.empty()) put("trajcast.provenance.training_data_sha256", p.training_data_sha256);
  // settings_json is JSON text: put() writes it quoted, so it reads back as that string.
  if (!p.settings_json.empty()) put("trajcast.provenance.settings_json", p.settings_json);
  if (!p.tool_version.empty()) put("trajcast.provenance.tool_version", p.tool_version);
  if (!p.created_utc.empty()) put("trajcast.provenance.created_utc", p.created_utc);
  if (!p.metrics.empty()) {
    Json m = Json::object();
    for (const auto& [k, v] : p.metrics) m[k] = v;
    put("trajcast.provenance.metrics", m);
  }
  return kv;
}

}  // namespace trajcast::onnx_io::detail
