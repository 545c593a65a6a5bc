// trajcast export --checkpoint DIR/cnn_joint.ckpt --out model.tcm [--format tcm|onnx]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <utility>

#include "toolchain/cli/choice_option.h"
#include "toolchain/cli/commands.h"
#include "toolchain/export/export.h"
#include "toolchain/onnx/onnx.h"

namespace trajcast::cli {
namespace {

// --weights and --weights-layout.
constexpr std::pair<const char*, formats::WeightType> kWeightNames[] = {
    {"fp32", formats::WeightType::kFloat32}, {"fp16", formats::WeightType::kFloat16}, {"int8", formats::WeightType::kInt8}};
constexpr std::pair<const char*, formats::WeightLayout> kLayoutNames[] = {
    {"blocked16", formats::WeightLayout::kBlocked16},
    {"plain", formats::WeightLayout::kPlain},
    {"cortex-m7", formats::WeightLayout::kTapPairs4}};

enum class Format { kTcm, kOnnx };
constexpr std::pair<const char*, Format> kFormatNames[] = {{"tcm", Format::kTcm}, {"onnx", Format::kOnnx}};

struct ExportOptions {
  std::string checkpoint, out;
  Format format = Format::kTcm;
  double tolerance = 1e-3;
  exporter::ExportForm form;  // fold, weights, layout
  bool no_fold = false;
};

void RunExport(ExportOptions o) {
  exporter::ExportForm& form = o.form;
  form.fold = !o.no_fold;
  if (o.format == Format::kOnnx) {
    // The layer form in fp32 (what an ONNX graph of Conv / Gemm holds), checked as a model file
    // first, then written as ONNX and imported back (toolchain/onnx).
    form.fold = false;
    form.weights = formats::WeightType::kFloat32;
    form.layout = formats::WeightLayout::kPlain;
    form.fp16_when_within = false;
    form.layer_batch = 1;
    const exporter::ExportResult r = exporter::ExportCheckpointChecked(o.checkpoint, o.out, o.tolerance, form);
    std::printf("layer form checked: runtime vs Eigen forward on %zu test windows: max abs error %.3g px (limit %.3g px)\n",
                r.round_trip.windows, r.round_trip.max_abs_error, o.tolerance);
    for (const std::string& note : r.notes) std::printf("%s\n", note.c_str());
    for (const std::string& line : onnx_io::ExportOnnx(r.bytes, o.out, 1e-5)) std::printf("%s\n", line.c_str());
    return;
  }
  const exporter::ExportResult r = exporter::ExportCheckpoint(o.checkpoint, o.out, o.tolerance, form);
  std::printf("wrote %s (%zu bytes)\nround trip: runtime vs Eigen forward on %zu test windows: max abs error "
              "%.3g px (limit %.3g px), arena %zu bytes for 1 vehicle: OK\n",
              o.out.c_str(), r.bytes.size(), r.round_trip.windows, r.round_trip.max_abs_error, o.tolerance,
              r.round_trip.arena_bytes);
  for (const std::string& note : r.notes) std::printf("%s\n", note.c_str());
}

}  // namespace

void SetupExportCommand(CLI::App& app) {
  auto opt = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand("export", "Write a trained CNN as a model file for the runtime and check "
                                                "the runtime's forecasts against the Eigen forward pass");
  cmd->add_option("--checkpoint", opt->checkpoint, "DIR/cnn_<strategy>.ckpt from `trajcast train`")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", opt->out, "model file to write (.tcm, or .onnx with --format onnx)")->required();
  AddChoiceOption(cmd, "--format", &opt->format, kFormatNames, "format",
                  "tcm (the runtime's model file) or onnx (the layer form as ONNX opset 13 with the trajcast.* "
                  "metadata keys, docs/ONNX.md; checked by importing it back)",
                  true);
  cmd->add_option("--tolerance", opt->tolerance,
                  "largest allowed |runtime - Eigen| in px (fp16 weights: 0.25, int8 weights: 2 unless given)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("--no-fold", opt->no_fold,
                "keep the layers; by default a linear model is written in the exact folded form (schema 1.1)");
  AddChoiceOption(cmd, "--weights", &opt->form.weights, kWeightNames, "weights",
                  "folded weights precision: fp32, fp16 (half the bytes), or int8 (a quarter, one scale per kernel "
                  "and channel; schema 1.4); with fp16 and int8 the dense layers are stored in fp16 (schema 1.5). "
                  "Not given: fp16 when the model folds and the fp16 round trip is within 0.25 px (or a smaller "
                  "--tolerance), else fp32",
                  true)
      ->default_str("");  // no single default: the help text says which
  cmd->add_flag_callback(
      "--member-best", [opt] { opt->form.best_member = true; },
      "with a run trained with --ensemble K: write only the best-validation member (method cnn_<s>_best_member); "
      "by default all K members are written as one ensemble model (schema 1.6) whose forecast is their mean");
  cmd->add_option("--layer-batch", opt->form.layer_batch,
                  "vehicles per network call of ForecastAll for a model that keeps Conv1D layers (schema 1.6); "
                  "the runtime's scratch grows to that many vehicles' activations; 1 = one")
      ->capture_default_str()->check(CLI::Range(1, 16));
  AddChoiceOption(cmd, "--weights-layout", &opt->form.layout, kLayoutNames, "weights layout",
                  "folded and Conv1D weights order: blocked16 (16-channel blocks, what the SIMD kernels stream; plain when the "
                  "width is not a multiple of 16), plain (what a schema 1.1 runtime reads), or cortex-m7 (with int8: the folded kernels in the "
                  "tap pairs the Cortex-M7 SMLAD kernel reads and int8 dense layers, schema 1.6; else as blocked16)",
                  true);
  cmd->callback([opt, cmd] {
    if (opt->format == Format::kOnnx && (cmd->count("--weights") + cmd->count("--weights-layout") + cmd->count("--layer-batch") > 0)) {
      throw CLI::ValidationError("--format onnx", "writes the fp32 layer form; --weights, --weights-layout and --layer-batch do not apply");
    }
    if (cmd->count("--tolerance") == 0) {
      if (opt->form.weights == formats::WeightType::kFloat16) opt->tolerance = 0.25;  // 0.14 px on a KITTI model, ADE unchanged
      if (opt->form.weights == formats::WeightType::kInt8) opt->tolerance = 2.0;
    }
    // No --weights: fp16 where the model folds and its round trip holds (0.25 px, or a smaller
    // --tolerance), else fp32 (the export says why).
    if (cmd->count("--weights") == 0) {
      opt->form.fp16_when_within = true;
      if (cmd->count("--tolerance") > 0) opt->form.fp16_tolerance = std::min(opt->form.fp16_tolerance, opt->tolerance);
    }
    RunExport(*opt);
  });
}

}  // namespace trajcast::cli
