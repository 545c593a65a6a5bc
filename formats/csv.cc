#include "formats/csv.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace trajcast::formats {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

void SplitFields(std::string_view line, std::vector<std::string_view>* out) {
  out->clear();
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out->push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return;
    start = comma + 1;
  }
}

}  // namespace

CsvReader::CsvReader(std::string_view text, std::string name, std::vector<std::string_view> columns, size_t required)
    : text_(text), name_(std::move(name)), columns_(std::move(columns)), required_(required),
      index_of_(columns_.size(), -1) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (text_.substr(0, kBom.size()) == kBom) text_.remove_prefix(kBom.size());
}

void CsvReader::Fail(const std::string& what) const {
  throw std::runtime_error(name_ + ":" + std::to_string(line_) + ": " + what);
}

bool CsvReader::NextLine(std::string_view* out) {
  while (pos_ < text_.size()) {
    const size_t end = text_.find('\n', pos_);
    const std::string_view raw = text_.substr(pos_, end == std::string_view::npos ? std::string_view::npos : end - pos_);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++line_;
    const std::string_view trimmed = Trim(raw);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    *out = trimmed;
    return true;
  }
  return false;
}

void CsvReader::ReadHeader(std::string_view header) {
  SplitFields(header, &fields_);
  for (size_t i = 0; i < fields_.size(); ++i) {
    size_t c = 0;
    while (c < columns_.size() && fields_[i] != columns_[c]) ++c;
    if (c == columns_.size()) {
      std::string expected;
      for (size_t k = 0; k < columns_.size(); ++k) {
        expected += (k == 0 ? "" : k == required_ ? " and optionally " : ",") + std::string(columns_[k]);
      }
      Fail("unknown column '" + std::string(fields_[i]) + "' (expected " + expected + ")");
    }
    if (index_of_[c] >= 0) Fail("column '" + std::string(fields_[i]) + "' appears twice");
    index_of_[c] = static_cast<int>(i);
  }
  for (size_t c = 0; c < required_; ++c) {
    if (index_of_[c] < 0) Fail("header lacks the required column '" + std::string(columns_[c]) + "'");
  }
  num_fields_ = fields_.size();
  have_header_ = true;
}

bool CsvReader::Next() {
  std::string_view l;
  if (!have_header_) {
    if (!NextLine(&l)) throw std::runtime_error(name_ + ": empty file (no header row)");
    ReadHeader(l);
  }
  if (!NextLine(&l)) return false;
  SplitFields(l, &fields_);
  if (fields_.size() != num_fields_) {
    Fail("expected " + std::to_string(num_fields_) + " fields, found " + std::to_string(fields_.size()));
  }
  return true;
}

std::string_view CsvReader::Field(size_t column) const {
  return Has(column) ? fields_[static_cast<size_t>(index_of_[column])] : std::string_view();
}

int64_t CsvReader::Int(size_t column) const {
  const std::string_view s = Field(column);
  int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) {
    Fail("column '" + std::string(columns_[column]) + "': '" + std::string(s) + "' is not an integer");
  }
  return v;
}

float CsvReader::Float(size_t column) const {
  // strtod on a copy: locale-proof enough for "C", exponents accepted.
  const std::string tmp(Field(column));
  char* end = nullptr;
  const double v = std::strtod(tmp.c_str(), &end);
  const std::string col(columns_[column]);
  if (tmp.empty() || end != tmp.c_str() + tmp.size()) Fail("column '" + col + "': '" + tmp + "' is not a number");
  if (!std::isfinite(v)) Fail("column '" + col + "': '" + tmp + "' is not finite");
  if (std::fabs(v) > 3.4e38) Fail("column '" + col + "': '" + tmp + "' is out of range for a float");
  return static_cast<float>(v);
}

}  // namespace trajcast::formats
