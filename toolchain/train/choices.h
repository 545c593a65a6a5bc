// A setting's choices as one table of {name, value} pairs, defined beside what it sets: the CLI's
// flags parse with the table (cli/choice_option.h) and run.json records the names with it.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_CHOICES_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_CHOICES_H_

#include <cstddef>
#include <utility>

namespace trajcast::train {

template <typename T, size_t N>
const char* ChoiceName(const std::pair<const char*, T> (&choices)[N], T value) {
  for (const auto& [name, v] : choices) {
    if (v == value) return name;
  }
  return "?";
}

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_CHOICES_H_
