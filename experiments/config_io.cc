#include "experiments/config_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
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
  if (std::isinf(r.min)) {
    out << "(at most " << r.max << ")";
  } else if (std::isinf(r.max)) {
    out << "(at least " << r.min << ")";
  } else {
    out << "[" << r.min << ", " << r.max << "]";
  }
  return out.str();
}

std::vector<std::string> Words(const std::string& name) {
  std::vector<std::string> words;
  std::string word;
  std::istringstream in(name);
  while (std::getline(in, word, '_')) {
    if (!word.empty()) words.push_back(word);
  }
  return words;
}

// True when the words of `a` appear in `b` in the same order, not necessarily adjacent.
bool IsSubsequence(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  size_t i = 0;
  for (size_t j = 0; j < b.size() && i < a.size(); ++j) i += a[i] == b[j];
  return i == a.size();
}

// The field names of a Validate() message in the order it mentions them, each as its
// spellings, longest first. The messages name a field in forms like
// "OccupancyGridParams.p_hit is invalid", "DepthCameraParams::Validate: fov_deg must ...",
// "NetworkParams: latency_s = ...", "ForestParams: area_min/area_max must ...",
// "FormationPlannerParams::Validate: clearance.start_slack = ..." and
// "QuadrotorParams::Validate: inertia_B[2] must ...". A name is a run of letters, digits, '_',
// '.' and "[k]" indices; the indices go, and the dotted parts give every tail joined by '_'
// ("clearance_start_slack", "start_slack"; a struct prefix such as "OccupancyGridParams." falls
// off this way). A member's frame suffix "_B" or "_W" (inertia_B, start_W) goes too.
std::vector<std::vector<std::string>> FieldNames(const std::string& message) {
  std::vector<std::vector<std::string>> names;
  size_t i = 0;
  while (i < message.size()) {
    auto is_name_char = [&](size_t k) {
      const char c = message[k];
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' ||
             c == ']';
    };
    if (!is_name_char(i)) {
      ++i;
      continue;
    }
    std::string token;
    for (; i < message.size() && is_name_char(i); ++i) token += message[i];
    token = std::regex_replace(token, std::regex(R"(\[[0-9]*\])"), "");
    if (token.empty() || std::isdigit(static_cast<unsigned char>(token[0]))) continue;
    std::vector<std::string> parts;
    std::string part;
    std::istringstream in(token);
    while (std::getline(in, part, '.')) {
      if (!part.empty()) parts.push_back(part);
    }
    std::vector<std::string> spellings;
    for (size_t first = 0; first < parts.size(); ++first) {
      std::string name;
      for (size_t k = first; k < parts.size(); ++k) name += (k > first ? "_" : "") + parts[k];
      if (name.size() > 2 && (name.ends_with("_B") || name.ends_with("_W"))) {
        name.resize(name.size() - 2);
      }
      spellings.push_back(name);
    }
    if (!spellings.empty()) names.push_back(spellings);
  }
  return names;
}

// The keys among `keys` that a Validate() message names, best first: a key spelled as one of
// its names, in the message's order; then, for a name of two or more words, the one key whose
// words and the name's words are one a subsequence of the other (num_particles: particles,
// yaw_plan_points: yaw_points, max_distance: esdf_max_distance). A word alone ("must", a
// struct's name) never matches that way.
std::vector<std::string> MessageKeys(const std::string& message,
                                     const std::set<std::string>& keys) {
  const std::vector<std::vector<std::string>> names = FieldNames(message);
  std::vector<std::string> found;
  auto add = [&](const std::string& key) {
    if (std::find(found.begin(), found.end(), key) == found.end()) found.push_back(key);
  };
  for (const std::vector<std::string>& spellings : names) {
    for (const std::string& name : spellings) {
      if (keys.count(name)) {
        add(name);
        break;
      }
    }
  }
  for (const std::vector<std::string>& spellings : names) {
    for (const std::string& name : spellings) {
      const std::vector<std::string> words = Words(name);
      if (words.size() < 2) continue;
      std::vector<std::string> similar;
      for (const std::string& key : keys) {
        const std::vector<std::string> key_words = Words(key);
        if (IsSubsequence(key_words, words) || IsSubsequence(words, key_words)) {
          similar.push_back(key);
        }
      }
      if (similar.size() == 1) {
        add(similar.front());
        break;
      }
    }
  }
  return found;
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

void YamlReader::FailValidate(const std::string& what) const {
  // A key this map holds comes first (the value the author wrote, rather than a default it
  // made invalid); a named key this map does not hold is reported at the map's line.
  const std::vector<std::string> keys = MessageKeys(what, visited_);
  for (const std::string& key : keys) {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == key) Fail(it->first, key, what);
    }
  }
  Fail(node_, keys.empty() ? "" : keys.front(), what);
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
