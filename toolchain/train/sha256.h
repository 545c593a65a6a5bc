// SHA-256 (FIPS 180-4) of a byte string, as lower-case hex: the provenance hash of training data.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_SHA256_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_SHA256_H_

#include <string>
#include <string_view>

namespace trajcast::train {

std::string Sha256Hex(std::string_view bytes);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_SHA256_H_
