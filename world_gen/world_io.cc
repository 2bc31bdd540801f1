#include "world_gen/world_io.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/bounded_read.h"

namespace canopy::world_gen {
namespace {

using nlohmann::json;

constexpr int kFormatVersion = 1;

json Vec(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }
json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(source_ + ": " + key + ": " + what);
  }

  void ExpectKeys(const json& j, const std::string& where, std::set<std::string> allowed) const {
    if (!j.is_object()) Fail(where, "expected an object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!allowed.count(it.key())) Fail(where + "." + it.key(), "unknown key");
    }
  }

  const json& Get(const json& j, const std::string& where, const std::string& key) const {
    auto it = j.find(key);
    if (it == j.end()) Fail(where + "." + key, "missing");
    return *it;
  }

  double Number(const json& j, const std::string& where, const std::string& key) const {
    const json& v = Get(j, where, key);
    if (!v.is_number()) Fail(where + "." + key, "expected a number");
    return v.get<double>();
  }

  int Integer(const json& j, const std::string& where, const std::string& key) const {
    const json& v = Get(j, where, key);
    if (!v.is_number_integer()) Fail(where + "." + key, "expected an integer");
    return v.get<int>();
  }

  std::string String(const json& j, const std::string& where, const std::string& key) const {
    const json& v = Get(j, where, key);
    if (!v.is_string()) Fail(where + "." + key, "expected a string");
    return v.get<std::string>();
  }

  template <int N>
  Eigen::Matrix<double, N, 1> Vector(const json& j, const std::string& where,
                                     const std::string& key) const {
    const json& v = Get(j, where, key);
    if (!v.is_array() || v.size() != N) {
      Fail(where + "." + key, "expected an array of " + std::to_string(N) + " numbers");
    }
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) {
      if (!v[i].is_number()) Fail(where + "." + key, "expected numbers");
      out[i] = v[i].get<double>();
    }
    return out;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

}  // namespace

std::string WorldToJson(const WorldDescription& world) {
  json j;
  j["format_version"] = kFormatVersion;
  j["name"] = world.name;
  j["ground_z"] = world.ground_z;
  j["bounds_min"] = Vec(world.bounds_min);
  j["bounds_max"] = Vec(world.bounds_max);
  json cylinders = json::array();
  for (const Cylinder& c : world.cylinders) {
    cylinders.push_back({{"id", c.id},
                         {"kind", c.kind},
                         {"center", Vec(c.center_W)},
                         {"radius", c.radius},
                         {"height", c.height}});
  }
  json boxes = json::array();
  for (const Box& b : world.boxes) {
    boxes.push_back({{"id", b.id},
                     {"kind", b.kind},
                     {"center", Vec(b.center_W)},
                     {"half_extents", Vec(b.half_extents)},
                     {"yaw", b.yaw}});
  }
  j["cylinders"] = std::move(cylinders);
  j["boxes"] = std::move(boxes);
  return j.dump(1) + "\n";
}

WorldDescription WorldFromJson(const std::string& text, const std::string& source) {
  Reader r(source);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // syntax, and numbers out of range ('1e999')
    r.Fail("<document>", std::string("not valid JSON: ") + e.what());
  }
  r.ExpectKeys(j, "world",
               {"format_version", "name", "ground_z", "bounds_min", "bounds_max", "cylinders",
                "boxes"});
  if (r.Integer(j, "world", "format_version") != kFormatVersion) {
    r.Fail("world.format_version", "unsupported version (expected " +
                                       std::to_string(kFormatVersion) + ")");
  }
  WorldDescription w;
  w.name = r.String(j, "world", "name");
  w.ground_z = r.Number(j, "world", "ground_z");
  w.bounds_min = r.Vector<2>(j, "world", "bounds_min");
  w.bounds_max = r.Vector<2>(j, "world", "bounds_max");
  const json& cyl = r.Get(j, "world", "cylinders");
  if (!cyl.is_array()) r.Fail("world.cylinders", "expected an array");
  for (size_t i = 0; i < cyl.size(); ++i) {
    const std::string where = "cylinders[" + std::to_string(i) + "]";
    r.ExpectKeys(cyl[i], where, {"id", "kind", "center", "radius", "height"});
    Cylinder c;
    c.id = r.Integer(cyl[i], where, "id");
    c.kind = r.String(cyl[i], where, "kind");
    c.center_W = r.Vector<2>(cyl[i], where, "center");
    c.radius = r.Number(cyl[i], where, "radius");
    c.height = r.Number(cyl[i], where, "height");
    w.cylinders.push_back(c);
  }
  const json& boxes = r.Get(j, "world", "boxes");
  if (!boxes.is_array()) r.Fail("world.boxes", "expected an array");
  for (size_t i = 0; i < boxes.size(); ++i) {
    const std::string where = "boxes[" + std::to_string(i) + "]";
    r.ExpectKeys(boxes[i], where, {"id", "kind", "center", "half_extents", "yaw"});
    Box b;
    b.id = r.Integer(boxes[i], where, "id");
    b.kind = r.String(boxes[i], where, "kind");
    b.center_W = r.Vector<3>(boxes[i], where, "center");
    b.half_extents = r.Vector<3>(boxes[i], where, "half_extents");
    b.yaw = r.Number(boxes[i], where, "yaw");
    w.boxes.push_back(b);
  }
  try {
    Validate(w);
  } catch (const std::invalid_argument& e) {
    r.Fail("world", e.what());
  }
  return w;
}

void SaveWorld(const WorldDescription& world, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("SaveWorld: cannot open " + tmp + " for writing");
    out << WorldToJson(world);
    if (!out.good()) throw std::runtime_error("SaveWorld: write failed: " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("SaveWorld: cannot rename " + tmp + " to " + path);
  }
}

WorldDescription LoadWorld(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("LoadWorld: cannot open " + path);
  const std::optional<std::string> text = ReadAtMost(in, kMaxWorldFileBytes);
  if (!text) {
    throw std::invalid_argument(path + ": <document>: larger than " +
                                std::to_string(kMaxWorldFileBytes >> 20) + " MiB");
  }
  return WorldFromJson(*text, path);
}

}  // namespace canopy::world_gen
