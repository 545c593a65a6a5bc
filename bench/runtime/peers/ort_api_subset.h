// The few entries of ONNX Runtime's C API that peers/ort_peer.cc calls, declared here because the
// npm package onnxruntime-node ships libonnxruntime.so but no headers. The C API is a table of
// function pointers (struct OrtApi) reached through the one exported symbol OrtGetApiBase; its
// order is part of ORT's stable ABI (entries are only ever appended). The slot numbers below
// were counted from ORT's public onnxruntime_c_api.h; every entry we use dates from API
// version 1. Objects are opaque; every function returns an OrtStatus* (nullptr = success).
#ifndef TRAJCAST_BENCH_RUNTIME_PEERS_ORT_API_SUBSET_H_
#define TRAJCAST_BENCH_RUNTIME_PEERS_ORT_API_SUBSET_H_

#include <cstddef>
#include <cstdint>

namespace trajcast::bench::ort {

struct Status;
struct Env;
struct Session;
struct SessionOptions;
struct MemoryInfo;
struct Value;
struct RunOptions;

constexpr uint32_t kApiVersion = 13;  // any version >= 1 has every slot used here
constexpr int kLoggingWarning = 2;    // OrtLoggingLevel ORT_LOGGING_LEVEL_WARNING
constexpr int kEnableAll = 99;        // GraphOptimizationLevel ORT_ENABLE_ALL
constexpr int kSequential = 0;        // ExecutionMode ORT_SEQUENTIAL
constexpr int kArenaAllocator = 1;    // OrtAllocatorType OrtArenaAllocator
constexpr int kMemTypeDefault = 0;    // OrtMemType OrtMemTypeDefault
constexpr int kFloat = 1;             // ONNXTensorElementDataType FLOAT

// Slot numbers in struct OrtApi (0-based, each slot one function pointer).
enum Slot : size_t {
  kGetErrorMessage = 2,
  kCreateEnv = 3,
  kCreateSessionFromArray = 8,
  kRun = 9,
  kCreateSessionOptions = 10,
  kSetSessionExecutionMode = 13,
  kSetSessionGraphOptimizationLevel = 23,
  kSetIntraOpNumThreads = 24,
  kSetInterOpNumThreads = 25,
  kCreateTensorWithDataAsOrtValue = 49,
  kGetTensorMutableData = 51,
  kCreateCpuMemoryInfo = 69,
  kReleaseEnv = 92,
  kReleaseStatus = 93,
  kReleaseMemoryInfo = 94,
  kReleaseSession = 95,
  kReleaseValue = 96,
  kReleaseSessionOptions = 100,
};

struct ApiBase {  // struct OrtApiBase
  const void* (*GetApi)(uint32_t version);
  const char* (*GetVersionString)();
};
using GetApiBaseFn = const ApiBase* (*)();

using GetErrorMessageFn = const char* (*)(const Status*);
using CreateEnvFn = Status* (*)(int level, const char* logid, Env** out);
using CreateSessionFromArrayFn = Status* (*)(const Env*, const void* data, size_t size, const SessionOptions*,
                                             Session** out);
using RunFn = Status* (*)(Session*, const RunOptions*, const char* const* input_names, const Value* const* inputs,
                          size_t input_count, const char* const* output_names, size_t output_count,
                          Value** outputs);
using CreateSessionOptionsFn = Status* (*)(SessionOptions** out);
using SetIntFn = Status* (*)(SessionOptions*, int);  // execution mode, optimisation level, thread counts
using CreateTensorWithDataFn = Status* (*)(const MemoryInfo*, void* data, size_t bytes, const int64_t* shape,
                                           size_t rank, int element_type, Value** out);
using GetTensorMutableDataFn = Status* (*)(Value*, void** out);
using CreateCpuMemoryInfoFn = Status* (*)(int allocator_type, int mem_type, MemoryInfo** out);
template <typename T>
using ReleaseFn = void (*)(T*);

// The table as an array of slots; At<F>(slot) reads one entry with its type.
struct Api {
  const void* const* slots;
  template <typename F>
  F At(Slot s) const {
    return reinterpret_cast<F>(const_cast<void*>(slots[s]));
  }
};

}  // namespace trajcast::bench::ort

#endif  // TRAJCAST_BENCH_RUNTIME_PEERS_ORT_API_SUBSET_H_
