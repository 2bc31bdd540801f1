#include "experiments/config_io.h"

#include <fmt/format.h>

#include <regex>
#include <set>
#include <sstream>

namespace canopy::experiments {

std::string PrintableValue(const std::string& text) {
  constexpr size_t kMaxBytes = 40;
  std::string out;
  size_t i = 0;
  for (; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (out.size() >= kMaxBytes && (c & 0xc0) != 0x80) break;
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += text[i];
    }
  }
  if (i < text.size()) out += fmt::format("... ({} bytes)", text.size());
  return out;
}

namespace {

std::string Describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + PrintableValue(n.Scalar()) + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "null";
}

// A quoted scalar ('3' or "3") is a string to YAML, whatever its text.
bool IsQuoted(const YAML::Node& n) { return n.Tag() == "!"; }

// Numbers must be written in decimal: YAML 1.1 readers take 010 for octal 8 and 0x10 for 16,
// which a scenario's author rarely means; a leading zero is refused rather than guessed at.
bool IsDecimal(const std::string& text, bool integer) {
  static const std::regex kInteger(R"([-+]?(0|[1-9][0-9]*))");
  static const std::regex kReal(R"([-+]?((0|[1-9][0-9]*)(\.[0-9]*)?|\.[0-9]+)([eE][-+]?[0-9]+)?)");
  return std::regex_match(text, integer ? kInteger : kReal);
}

std::string FormatRange(Range r) {
  std::ostringstream out;
  out << "[" << r.min << ", " << r.max << "]";
  return out.str();
}

}  // namespace

bool IsPrintableUtf8(const std::string& text) {
  size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    int extra = 0;
    std::uint32_t code = 0;
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) return false;
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      extra = 1, code = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      extra = 2, code = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      extra = 3, code = c & 0x07;
    } else {
      return false;
    }
    if (i + static_cast<size_t>(extra) >= text.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(text[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      code = (code << 6) | (d & 0x3f);
    }
    // Overlong forms, surrogates and code points past U+10FFFF are not UTF-8.
    static constexpr std::uint32_t kMinOfLength[4] = {0, 0x80, 0x800, 0x10000};
    if (code < kMinOfLength[extra] || (code >= 0xd800 && code <= 0xdfff) || code > 0x10ffff) {
      return false;
    }
    i += static_cast<size_t>(extra) + 1;
  }
  return true;
}

YamlReader::YamlReader(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {}

void YamlReader::Fail(const YAML::Node& at, const std::string& key, const std::string& what) const {
  const int at_line = (at.IsDefined() && at.Mark().line >= 0) ? at.Mark().line + 1 : line();
  throw ScenarioError(file_, at_line, key.empty() ? (path_.empty() ? "<root>" : path_) : Join(key),
                      what);
}

YAML::Node YamlReader::Take(const char* key) {
  visited_.insert(key);
  return node_[key];
}

void YamlReader::Finish() const {
  // YAML keeps every copy of a repeated key and a lookup finds only the first, so a second
  // `mission:` would be ignored without a word.
  std::set<std::string> seen;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    if (!it->first.IsScalar()) {
      Fail(it->first, "", "expected a plain key, got " + Describe(it->first));
    }
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) Fail(it->first, key, "duplicate key");
    if (!visited_.count(key)) Fail(it->first, key, "unknown key");
  }
}

double YamlReader::Number(const YAML::Node& n, const char* key, Range range) const {
  if (!n.IsScalar() || IsQuoted(n)) {
    Fail(n, key, "expected a number, got " + std::string(IsQuoted(n) ? "the string " : "") +
                     Describe(n));
  }
  double v = 0.0;
  if (!YAML::convert<double>::decode(n, v)) {
    // A decimal beyond a double's range (1.8e308) is a number, only too large.
    if (IsDecimal(n.Scalar(), false)) {
      Fail(n, key, "value " + PrintableValue(n.Scalar()) + " out of range " + FormatRange(range));
    }
    Fail(n, key, "expected a number, got " + Describe(n));
  }
  if (!std::isfinite(v)) Fail(n, key, "must be finite, got " + PrintableValue(n.Scalar()));
  if (!IsDecimal(n.Scalar(), false)) {
    Fail(n, key, "expected a number in decimal, got " + Describe(n));
  }
  if (v < range.min || v > range.max) {
    Fail(n, key, "value " + PrintableValue(n.Scalar()) + " out of range " + FormatRange(range));
  }
  return v;
}

void YamlReader::Field(const char* key, double& value, Range range) {
  const YAML::Node n = Take(key);
  if (n) value = Number(n, key, range);
}

void YamlReader::Field(const char* key, int& value, Range range) {
  const YAML::Node n = Take(key);
  if (!n) return;
  long long v = 0;
  if (!n.IsScalar() || IsQuoted(n) || !YAML::convert<long long>::decode(n, v)) {
    Fail(n, key, "expected an integer, got " + std::string(IsQuoted(n) ? "the string " : "") +
                     Describe(n));
  }
  if (!IsDecimal(n.Scalar(), true)) {
    Fail(n, key, "expected an integer in decimal, got " + Describe(n));
  }
  if (v < range.min || v > range.max || v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max()) {
    Fail(n, key, "value " + PrintableValue(n.Scalar()) + " out of range " + FormatRange(range));
  }
  value = static_cast<int>(v);
}

void YamlReader::Field(const char* key, std::uint64_t& value) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsScalar() || IsQuoted(n) || n.Scalar().empty() || n.Scalar()[0] == '-' ||
      !IsDecimal(n.Scalar(), true) || !YAML::convert<std::uint64_t>::decode(n, value)) {
    Fail(n, key, "expected a non-negative integer, got " + Describe(n));
  }
}

void YamlReader::Field(const char* key, bool& value) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, value)) {
    Fail(n, key, "expected true or false, got " + Describe(n));
  }
}

void YamlReader::Field(const char* key, std::string& value) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsScalar()) Fail(n, key, "expected a string, got " + Describe(n));
  if (!IsPrintableUtf8(n.Scalar())) {
    Fail(n, key, "expected printable UTF-8 text (no control characters)");
  }
  value = n.Scalar();
}

void YamlReader::Choice(const char* key, std::string& value,
                        const std::vector<std::string>& choices) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsScalar()) Fail(n, key, "expected a string, got " + Describe(n));
  for (const std::string& c : choices) {
    if (c == n.Scalar()) {
      value = c;
      return;
    }
  }
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  Fail(n, key, Describe(n) + " is not one of: " + list);
}

void YamlReader::Field(const char* key, Eigen::Vector2d& value, Range range) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsSequence() || n.size() != 2) Fail(n, key, "expected a list of 2 numbers");
  for (int i = 0; i < 2; ++i) value[i] = Number(n[i], key, range);
}

void YamlReader::Field(const char* key, Eigen::Vector3d& value, Range range) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsSequence() || n.size() != 3) Fail(n, key, "expected a list of 3 numbers");
  for (int i = 0; i < 3; ++i) value[i] = Number(n[i], key, range);
}

void YamlReader::Field(const char* key, std::optional<Eigen::Vector3d>& value, Range range) {
  if (!node_[key]) {
    visited_.insert(key);
    return;
  }
  Eigen::Vector3d v = value.value_or(Eigen::Vector3d::Zero());
  Field(key, v, range);
  value = v;
}

void YamlReader::Field(const char* key, std::vector<Eigen::Vector3d>& value, Range range) {
  const YAML::Node n = Take(key);
  if (!n) return;
  if (!n.IsSequence()) Fail(n, key, "expected a list of [x, y, z] points");
  value.clear();
  for (size_t i = 0; i < n.size(); ++i) {
    const YAML::Node p = n[i];
    if (!p.IsSequence() || p.size() != 3) Fail(p, key, "expected [x, y, z] at index " + std::to_string(i));
    value.emplace_back(Number(p[0], key, range), Number(p[1], key, range), Number(p[2], key, range));
  }
}

namespace {
// Shortest text that reads back to the same double.
std::string Shortest(double x) { return fmt::format("{}", x); }
}  // namespace

void YamlWriter::Field(const char* key, const double& value, Range) {
  *out_ << YAML::Key << key << YAML::Value << Shortest(value);
}
void YamlWriter::Field(const char* key, const int& value, Range) {
  *out_ << YAML::Key << key << YAML::Value << value;
}
void YamlWriter::Field(const char* key, const std::uint64_t& value) {
  *out_ << YAML::Key << key << YAML::Value << value;
}
void YamlWriter::Field(const char* key, const bool& value) {
  *out_ << YAML::Key << key << YAML::Value << value;
}
void YamlWriter::Field(const char* key, const std::string& value) {
  *out_ << YAML::Key << key << YAML::Value << value;
}
void YamlWriter::Field(const char* key, const Eigen::Vector2d& value, Range) {
  *out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << Shortest(value.x())
        << Shortest(value.y()) << YAML::EndSeq;
}
void YamlWriter::Field(const char* key, const Eigen::Vector3d& value, Range) {
  *out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << Shortest(value.x())
        << Shortest(value.y()) << Shortest(value.z()) << YAML::EndSeq;
}
void YamlWriter::Field(const char* key, const std::optional<Eigen::Vector3d>& value, Range r) {
  if (value) Field(key, *value, r);
}
void YamlWriter::Field(const char* key, const std::vector<Eigen::Vector3d>& value, Range) {
  *out_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const Eigen::Vector3d& p : value) {
    *out_ << YAML::Flow << YAML::BeginSeq << Shortest(p.x()) << Shortest(p.y()) << Shortest(p.z())
          << YAML::EndSeq;
  }
  *out_ << YAML::EndSeq;
}

}  // namespace canopy::experiments
