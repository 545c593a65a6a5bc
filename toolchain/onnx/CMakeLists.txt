# ONNX in and out (docs/ONNX.md): Debian's libonnx protobuf classes, the exporter's folding library
# and the runtime (for the checks). Toolchain only: the runtime never links protobuf. Built with the
# toolchain and in the fuzz build (fuzz/onnx_import_fuzz.cc), from the top CMakeLists.txt.
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(trajcast_onnx STATIC proto.cc meta.cc graph.cc eval.cc check.cc write.cc)
target_include_directories(trajcast_onnx PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_onnx PUBLIC trajcast_formats trajcast_runtime nlohmann_json::nlohmann_json
                      PRIVATE onnx_proto protobuf::libprotobuf trajcast_fold trajcast_host)
trajcast_set_warnings(trajcast_onnx)
trajcast_host_target(trajcast_onnx)
