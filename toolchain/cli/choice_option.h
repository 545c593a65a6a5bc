// A flag that takes one of a few names, each mapped to a value (an enum or a bool) by one table
// of {name, value} pairs defined beside what it sets (e.g. train::kSplitModeNames next to
// SplitMode). The table is CLI11's transformer map: the flag stores the value, shows the default
// by its name (and, with list_in_help, the names as TEXT:{a,b}), and refuses any other name with
// "unknown <what> 'x' (a, b)" (exit 2).
#ifndef TRAJCAST_TOOLCHAIN_CLI_CHOICE_OPTION_H_
#define TRAJCAST_TOOLCHAIN_CLI_CHOICE_OPTION_H_

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <utility>

namespace trajcast::cli {

template <typename T, size_t N>
CLI::Option* AddChoiceOption(CLI::App* cmd, const std::string& flag, T* target,
                             const std::pair<const char*, T> (&choices)[N], const std::string& what,
                             const std::string& help, bool list_in_help = false) {
  std::string list, braces, current;
  for (const auto& [name, value] : choices) {
    list += (list.empty() ? "" : ", ") + std::string(name);
    braces += (braces.empty() ? "{" : ",") + std::string(name);
    if (value == *target) current = name;
  }
  braces += "}";
  CLI::Option* opt = cmd->add_option(flag, *target, help);
  opt->type_name("TEXT");
  opt->default_str(current);
  opt->transform(CLI::Validator(
      [&choices, what, list](std::string& text) -> std::string {
        for (const auto& [name, value] : choices) {
          if (text == name) {
            text = std::to_string(static_cast<long long>(value));  // what CLI11 then reads into T
            return std::string();
          }
        }
        return "unknown " + what + " '" + text + "' (" + list + ")";
      },
      list_in_help ? braces : ""));
  return opt;
}

}  // namespace trajcast::cli

#endif  // TRAJCAST_TOOLCHAIN_CLI_CHOICE_OPTION_H_
