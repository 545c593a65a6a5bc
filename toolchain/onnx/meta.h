// Inside toolchain/onnx: the metadata keys (docs/ONNX.md) between a ModelSpec and key/value text.
#ifndef TRAJCAST_TOOLCHAIN_ONNX_META_H_
#define TRAJCAST_TOOLCHAIN_ONNX_META_H_

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "formats/model_file.h"

namespace trajcast::onnx_io::detail {

// Everything of a ModelSpec but its networks, read from the keys: `props` are metadata_props
// (values JSON text, or a bare word read as a string), `meta` a JSON object (may be null). A key
// in both must agree; a required key missing, a trajcast.* key unknown, or a value of the wrong
// type throws "<name>: metadata key 'trajcast.x': ...".
formats::ModelSpec ReadMetadata(const std::vector<std::pair<std::string, std::string>>& props,
                                const nlohmann::json* meta, const std::string& name);

// The keys of a spec (values as JSON text), in the order docs/ONNX.md lists them.
std::vector<std::pair<std::string, std::string>> WriteMetadata(const formats::ModelSpec& spec);

}  // namespace trajcast::onnx_io::detail

#endif  // TRAJCAST_TOOLCHAIN_ONNX_META_H_
