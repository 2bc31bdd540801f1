#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "experiments/enum_names.h"

namespace canopy::experiments {

/// Bad input from the user: a command-line option, a file of a run or batch directory, a
/// scenario (ScenarioError). The front end exits 2 on it; every other exception is an internal
/// error, exit 1. The message names the option or the file (and the line where there is one).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input in a scenario: what() is "file:line: key: what is wrong".
class ScenarioError : public InputError {
 public:
  ScenarioError(const std::string& file, int line, const std::string& key, const std::string& what)
      : InputError(file + ":" + std::to_string(line) + ": " + key + ": " + what),
        file_(file), line_(line), key_(key) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

/// A value as an error message shows it: control characters escaped, and cut after 40 bytes
/// (at a character boundary, "... (N bytes)" added), so that a 100 KB value or a raw newline
/// cannot flood the message.
std::string PrintableValue(const std::string& text);

/// True when `text` is well-formed UTF-8 without control characters (what a name or path in a
/// scenario, and the JSON and YAML written from it, can hold).
bool IsPrintableUtf8(const std::string& text);

/// Inclusive numeric range for a field.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};
inline constexpr Range kAny{};
inline constexpr Range kPositive{1e-300, std::numeric_limits<double>::infinity()};
inline constexpr Range kNonNegative{0.0, std::numeric_limits<double>::infinity()};
/// An upper bound alone: a scenario limit where a library's Validate() has the lower bound.
constexpr Range AtMost(double max) { return Range{-std::numeric_limits<double>::infinity(), max}; }

/// Reads config structs from YAML with strict checks: every key must be known, every value of
/// the right type, finite and in range. Visitors are written once per struct as
/// `template <class V> void VisitFields(V& v, T& config)` and serve reading and writing alike.
class YamlReader {
 public:
  YamlReader(const YAML::Node& node, std::string file, std::string path);
  static constexpr bool kReading = true;

  void Field(const char* key, double& value, Range range = kAny);
  void Field(const char* key, int& value, Range range = kAny);
  void Field(const char* key, std::uint64_t& value);
  void Field(const char* key, bool& value);
  void Field(const char* key, std::string& value);
  void Field(const char* key, Eigen::Vector2d& value, Range range = kAny);
  void Field(const char* key, Eigen::Vector3d& value, Range range = kAny);
  void Field(const char* key, std::optional<Eigen::Vector3d>& value, Range range = kAny);
  void Field(const char* key, std::vector<Eigen::Vector3d>& value, Range range = kAny);
  /// A string restricted to `choices`.
  void Choice(const char* key, std::string& value, const std::vector<std::string>& choices);
  /// An enum, written by its name in `names`.
  template <class E, std::size_t N>
  void Enum(const char* key, E& value, const std::array<EnumName<E>, N>& names) {
    std::vector<std::string> choices;
    for (const EnumName<E>& n : names) choices.emplace_back(n.name);
    std::string name = NameOf(value, names);
    Choice(key, name, choices);
    for (const EnumName<E>& n : names) {
      if (name == n.name) value = n.value;
    }
  }

  /// Nested map: calls VisitFields(reader, config) on the sub-node when present.
  template <class T>
  void Section(const char* key, T& config) {
    const YAML::Node sub = Take(key);
    if (!sub) return;
    if (!sub.IsMap()) Fail(sub, key, "expected a map");
    YamlReader reader(sub, file_, Join(key));
    VisitFields(reader, config);
    reader.Finish();
    reader.RunValidate(config);
  }

  /// Checks that no unknown key is left; call once after visiting.
  void Finish() const;
  /// Calls config.Validate() if it exists, turning std::invalid_argument into a ScenarioError
  /// (see FailValidate).
  template <class T>
  void RunValidate(const T& config) const {
    if constexpr (requires { config.Validate(); }) {
      try {
        config.Validate();
      } catch (const std::invalid_argument& e) {
        FailValidate(e.what());
      }
    }
  }
  /// A Validate() message as a ScenarioError naming the key of this map that the message names
  /// (see MessageKeys in config_io.cc), at that key's line; at this map's line when the key is
  /// not written here or the message names none.
  [[noreturn]] void FailValidate(const std::string& what) const;
  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key, const std::string& what) const;
  bool Has(const char* key) const { return static_cast<bool>(node_[key]); }
  /// The value node of `key` in this map (undefined when absent), for a Fail at its line.
  YAML::Node At(const char* key) const {
    const YAML::Node& map = node_;
    return map[key];
  }
  int line() const { return node_.Mark().line + 1; }
  const std::string& file() const { return file_; }

 private:
  YAML::Node Take(const char* key);
  std::string Join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  double Number(const YAML::Node& n, const char* key, Range range) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> visited_;
};

/// Writes config structs as YAML through the same VisitFields functions (the resolved scenario).
class YamlWriter {
 public:
  explicit YamlWriter(YAML::Emitter* out) : out_(out) {}
  static constexpr bool kReading = false;

  void Field(const char* key, const double& value, Range = kAny);
  void Field(const char* key, const int& value, Range = kAny);
  void Field(const char* key, const std::uint64_t& value);
  void Field(const char* key, const bool& value);
  void Field(const char* key, const std::string& value);
  void Field(const char* key, const Eigen::Vector2d& value, Range = kAny);
  void Field(const char* key, const Eigen::Vector3d& value, Range = kAny);
  void Field(const char* key, const std::optional<Eigen::Vector3d>& value, Range = kAny);
  void Field(const char* key, const std::vector<Eigen::Vector3d>& value, Range = kAny);
  void Choice(const char* key, const std::string& value, const std::vector<std::string>&) {
    Field(key, value);
  }
  template <class E, std::size_t N>
  void Enum(const char* key, const E& value, const std::array<EnumName<E>, N>& names) {
    Field(key, std::string(NameOf(value, names)));
  }
  template <class T>
  void Section(const char* key, T& config) {
    *out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    VisitFields(*this, config);
    *out_ << YAML::EndMap;
  }

 private:
  YAML::Emitter* out_;
};

}  // namespace canopy::experiments
