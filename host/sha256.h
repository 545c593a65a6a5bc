// SHA-256 (FIPS 180-4) of a byte string, as lower-case hex: the provenance hash of training data.
#ifndef TRAJCAST_HOST_SHA256_H_
#define TRAJCAST_HOST_SHA256_H_

#include <string>
#include <string_view>

namespace trajcast::host {

std::string Sha256Hex(std::string_view bytes);

}  // namespace trajcast::host

#endif  // TRAJCAST_HOST_SHA256_H_
