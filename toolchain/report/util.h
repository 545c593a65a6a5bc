// trajcast_report internals shared by the report and the review page: reading files, HTML escaping,
// base64 data URIs and SHA-256 (standard library only).
#ifndef TRAJCAST_TOOLCHAIN_REPORT_UTIL_H_
#define TRAJCAST_TOOLCHAIN_REPORT_UTIL_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "host/sha256.h"

namespace trajcast::report {

// The whole file; throws std::runtime_error "PATH: cannot read" when it cannot be opened.
std::string ReadFileText(const std::string& path);

// &, <, >, " and ' as entities: safe in element text and in quoted attributes.
std::string HtmlEscape(std::string_view s);
// RFC 4648 base64 with padding.
std::string Base64(std::string_view bytes);
// "data:<mime>;base64,..." for embedding.
std::string DataUri(std::string_view mime, std::string_view bytes);
// "image/jpeg" for bytes that start like a JPEG (review sheets), else "image/png".
std::string_view ImageMime(std::string_view bytes);
// Lower-case hex SHA-256 of the bytes: the project's one implementation (host/sha256.h).
using host::Sha256Hex;

}  // namespace trajcast::report

#endif  // TRAJCAST_TOOLCHAIN_REPORT_UTIL_H_
