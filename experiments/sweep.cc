#include "experiments/sweep.h"

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "experiments/config_io.h"
#include "experiments/run_directory.h"

namespace canopy::experiments {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> SplitKey(const std::string& param) {
  std::vector<std::string> parts;
  std::stringstream in(param);
  for (std::string p; std::getline(in, p, '.');) parts.push_back(p);
  return parts;
}

// A scenario's file paths made absolute, so that its YAML can be written anywhere.
Scenario WithAbsolutePaths(Scenario s) {
  if (s.world.generator == WorldGenerator::kFile) {
    fs::path p(s.world.file);
    if (p.is_relative() && !s.source_dir.empty()) p = fs::path(s.source_dir) / p;
    s.world.file = fs::absolute(p).string();
  }
  return s;
}

// An error of the scenario made for a value, told as an error of that value: the schema's (or
// the generator's) message without its "<sweep>:line:" prefix, which names no file.
ScenarioError AtValue(const ScenarioError& e, const std::string& value, int value_index) {
  std::string what = e.what();
  const std::string prefix = e.file() + ":" + std::to_string(e.line()) + ": " + e.key() + ": ";
  if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
  return ScenarioError("--values", value_index, e.key(), "'" + PrintableValue(value) + "': " + what);
}

}  // namespace

Scenario WithParam(const Scenario& scenario, const std::string& param, const std::string& value,
                   int value_index) {
  const std::vector<std::string> keys = SplitKey(param);
  if (param.empty() || keys.empty() || param.back() == '.') {
    throw ScenarioError("--param", 1, PrintableValue(param), "not a dotted scenario key");
  }
  YAML::Node root = YAML::Load(ScenarioToYaml(WithAbsolutePaths(scenario)));
  // The resolved scenario spells out every key, so a key it lacks is not a scenario key.
  std::vector<YAML::Node> path = {root};
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const YAML::Node& at = path.back();
    if (!at.IsMap() || !at[keys[i]]) {
      throw ScenarioError("--param", 1, PrintableValue(param),
                          "no such key in scenario '" + scenario.name + "'");
    }
    path.push_back(at[keys[i]]);
  }
  if (!path.back().IsScalar()) {
    throw ScenarioError("--param", 1, PrintableValue(param),
                        "is a section, not a value (sweep one of its keys)");
  }
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--values", value_index, param,
                        "'" + PrintableValue(value) + "' is not a YAML value: " + e.msg);
  }
  if (!parsed.IsScalar()) {
    throw ScenarioError("--values", value_index, param,
                        "'" + PrintableValue(value) + "' is not a single value");
  }
  path.back() = parsed;  // assigns through the node into `root`
  YAML::Emitter out;
  out << root;
  try {
    Scenario s = ParseScenario(out.c_str(), "<sweep>");
    s.source_dir = scenario.source_dir;
    return s;
  } catch (const ScenarioError& e) {
    throw AtValue(e, value, value_index);
  }
}

std::string SweepPointName(const std::string& param, const std::string& value) {
  const std::vector<std::string> keys = SplitKey(param);
  return SafePathComponent((keys.empty() ? param : keys.back()) + "=" + value);
}

int RunSweep(const SweepOptions& o) {
  if (o.scenarios.empty()) throw InputError("sweep: at least one scenario");
  if (o.values.empty()) throw InputError("--values: at least one value");
  ValidateBatchOptions(o.batch);  // before anything is written, as every other check
  std::set<std::string> distinct(o.values.begin(), o.values.end());
  if (distinct.size() != o.values.size()) throw InputError("--values: a value is repeated");
  // Every point is checked (schema and world) before anything runs or is written.
  struct Point {
    std::string scenario_name, value;
    fs::path dir, scenario_file;
    std::string text;
  };
  std::vector<Point> points;
  std::set<std::string> names;
  nlohmann::json manifest = {{"param", o.param}, {"values", o.values}, {"scenarios", {}}};
  for (const std::string& arg : o.scenarios) {
    const Scenario base = LoadScenario(arg);
    const std::string folder = SafePathComponent(base.name);
    if (!names.insert(folder).second) {
      throw InputError("sweep: two scenarios are named '" + base.name + "'");
    }
    nlohmann::json dirs = nlohmann::json::array();
    for (std::size_t k = 0; k < o.values.size(); ++k) {
      const Scenario s = WithParam(base, o.param, o.values[k], static_cast<int>(k) + 1);
      try {
        BuildWorld(s);
      } catch (const ScenarioError& e) {
        throw AtValue(e, o.values[k], static_cast<int>(k) + 1);
      }
      Point p;
      p.scenario_name = base.name;
      p.value = o.values[k];
      p.dir = o.out_dir / folder / SweepPointName(o.param, o.values[k]);
      p.scenario_file = o.out_dir / folder / (SweepPointName(o.param, o.values[k]) + ".yaml");
      p.text = ScenarioToYaml(s);
      dirs.push_back((fs::path(folder) / SweepPointName(o.param, o.values[k])).string());
      points.push_back(std::move(p));
    }
    manifest["scenarios"].push_back({{"name", base.name}, {"batches", dirs}});
  }
  const fs::path manifest_file = o.out_dir / "sweep.json";
  const std::string manifest_text = manifest.dump(2) + "\n";
  if (fs::exists(manifest_file)) {
    std::ifstream in(manifest_file);
    std::ostringstream old;
    old << in.rdbuf();
    if (old.str() != manifest_text) {
      throw InputError(o.out_dir.string() + ": holds another sweep; use another --out");
    }
  }
  fs::create_directories(o.out_dir);
  WriteFileAtomic(manifest_file, manifest_text);
  int missing = 0;
  for (const Point& p : points) {
    fs::create_directories(p.scenario_file.parent_path());
    WriteFileAtomic(p.scenario_file, p.text);
    BatchOptions b = o.batch;
    b.scenario = fs::absolute(p.scenario_file).string();
    b.out_dir = p.dir;
    if (!b.quiet) {
      std::cerr << "sweep: " << p.scenario_name << ", " << o.param << " = " << p.value << "\n";
    }
    missing += RunBatch(b);
  }
  return missing;
}

}  // namespace canopy::experiments
