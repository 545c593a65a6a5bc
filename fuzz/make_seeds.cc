// Writes the seed corpora (and token dictionaries) for every fuzz target from valid inputs built
// here: models from formats::BuildModelFile, CSV and label text in each documented shape.
// Usage: fuzz_make_seeds OUT_DIR   -> OUT_DIR/<target>/seed_*, OUT_DIR/<target>.dict
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#if TRAJCAST_FUZZ_HAVE_ONNX
#include <stdexcept>

#include "toolchain/onnx/onnx.h"
#endif

namespace {

namespace fsys = std::filesystem;

void Write(const fsys::path& dir, const std::string& name, const std::string& bytes) {
  fsys::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

std::string AsString(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

// A sequence-target program: model, capacity, then ops (see sequence_fuzz.cc's decoder).
std::string SequenceSeed(uint8_t model, uint8_t capacity, int vehicles, int frames) {
  std::string s{static_cast<char>(model), static_cast<char>(capacity)};
  for (int f = 0; f < frames; ++f) {
    for (int v = 0; v < vehicles; ++v) {
      s += {0, static_cast<char>(v), 0, 0, static_cast<char>(10 + f), 0, 0, static_cast<char>(20 + v), 0};
    }
    s += {4, static_cast<char>(f % vehicles), 1};
  }
  s += {5, 8, 100, 6, 8, 0, 3, 7, 1};
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fsys::path out = argv[1];
  int i = 0;
  for (const auto& spec : trajcast::fuzz::SeedModelSpecs()) {
    const std::string bytes = AsString(trajcast::formats::BuildModelFile(spec));
    const std::string name = "seed_" + std::to_string(i++) + ".tcm";
    for (const char* t : {"model_loader", "model_struct", "model_file_reader"}) Write(out / t, name, bytes);
  }
#if TRAJCAST_FUZZ_HAVE_ONNX
  // The importer's seeds: the same models in layer form as ONNX (WriteOnnx refuses folded ones).
  i = 0;
  for (const auto& spec : trajcast::fuzz::SeedModelSpecs()) {
    try {
      Write(out / "onnx_import", "seed_" + std::to_string(i++) + ".onnx", AsString(trajcast::onnx_io::WriteOnnx(spec)));
    } catch (const std::runtime_error&) {
    }
  }
  Write(out, "onnx_import.dict",
        "\"Conv\"\n\"Relu\"\n\"MaxPool\"\n\"GlobalMaxPool\"\n\"ReduceMax\"\n\"Flatten\"\n\"Reshape\"\n\"Squeeze\"\n"
        "\"Gemm\"\n\"MatMul\"\n\"Add\"\n\"Identity\"\n\"Constant\"\n\"kernel_shape\"\n\"pads\"\n\"transB\"\n"
        "\"trajcast.alpha\"\n\"trajcast.strategy\"\n\"independent\"\n\"x,y,w,h\"\n\"trajcast.ensemble_size\"\n");
#endif
  for (int m = 0; m < 8; ++m) Write(out / "sequence", "seed_" + std::to_string(m), SequenceSeed(uint8_t(m), uint8_t(m % 4), 3, 12));

  const char* csv[] = {
      "sequence,track_id,frame,cx,cy,w,h\nv,1,0,10,20,5,5\nv,1,1,11,21,5,5\nv,2,0,100,200,8,8\n",
      ("sequence,track_id,frame,cx,cy,w,h,score,class,failed,kl_positive,kl_negative\n"
       "0001,3,5,1.5,2.5,3,4,0.9,car,0,0.1,0.2\n0001,3,7,1.5,2.5,3,4,0.8,car,0,0.1,0.2\n"),
      "\xEF\xBB\xBFsequence,track_id,frame,cx,cy,w,h\r\nv,1,0,10,20,5,5\r\n",
      "# comment\n\nframe,track_id,sequence,cx,cy,w,h,failed\n0,1,s,1e3,-2.5e-1,0,0,1\n",
  };
  i = 0;
  for (const char* c : csv) Write(out / "tracks_csv", "seed_" + std::to_string(i++) + ".csv", c);
  Write(out, "tracks_csv.dict",
        "\"sequence\"\n\"track_id\"\n\"frame\"\n\"cx\"\n\"cy\"\n\"w\"\n\"h\"\n\"score\"\n\"class\"\n\"failed\"\n"
        "\"kl_positive\"\n\"kl_negative\"\n\",\"\n\"\\x0a\"\n\"\\x0d\\x0a\"\n\"#\"\n\"1e308\"\n\"-0\"\n\"nan\"\n"
        "\"9223372036854775807\"\n\"-9223372036854775808\"\n\"0x1p-149\"\n");

  const char* kitti[] = {
      ("0 1 Car 0 0 -1.5 100 150 200 250 1.5 1.6 3.9 1 2 10 0.1\n"
       "1 1 Car 0 0 -1.5 101 151 201 251 1.5 1.6 3.9 1 2 10 0.1\n"
       "1 -1 DontCare -1 -1 -10 0 0 10 10 -1 -1 -1 -1000 -1000 -1000 -10\n"),
      "0 2 Van 0 1 0.2 5.5 6.5 7.5 8.5 2 2 5 0 0 20 0\r\n0 3 Pedestrian 0 0 0 1 1 2 2 1 1 1 0 0 5 0\r\n",
      "3 7 truck 0 0 0 10 10 30 40 3 3 9 1 1 30 0\n5 7 TRUCK 0 0 0 12 10 32 40 3 3 9 1 1 30 0\n",
  };
  i = 0;
  for (const char* k : kitti) Write(out / "kitti_labels", "seed_" + std::to_string(i++) + ".txt", k);
  Write(out, "kitti_labels.dict", "\"Car\"\n\"Van\"\n\"Truck\"\n\"DontCare\"\n\" \"\n\"-1\"\n\"1e308\"\n\"nan\"\n"
                                  "\"9223372036854775807\"\n\"99999999999999999999\"\n");

  const char* decisions[] = {
      "sequence,track_id,decision\nv,1,keep\nv,2,drop\n",
      "sequence,track_id,decision,label\nv,1,keep,failed\nv,2,drop,ok\nv,3,keep,\n",
      "# reviewed\nlabel,decision,track_id,sequence\r\nok,keep,-4,0001\r\n",
  };
  i = 0;
  for (const char* d : decisions) Write(out / "decisions_csv", "seed_" + std::to_string(i++) + ".csv", d);
  Write(out, "decisions_csv.dict", "\"sequence\"\n\"track_id\"\n\"decision\"\n\"label\"\n\"keep\"\n\"drop\"\n"
                                   "\"failed\"\n\"ok\"\n\",\"\n\"#\"\n");
  std::printf("seeds written to %s\n", out.c_str());
  return 0;
}
