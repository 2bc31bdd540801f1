#include "world_gen/world_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "world_gen/generators.h"

namespace canopy::world_gen {
namespace {

TEST(WorldIoTest, RoundTripsExactly) {
  GeneratedWorld g = GenerateForest(ForestParams{}, 4);
  Box b;
  b.id = 1000;
  b.center_W = Eigen::Vector3d(0.1, 1.0 / 3.0, 2.0);
  b.half_extents = Eigen::Vector3d(0.3, M_PI, 1e-3);
  b.yaw = 0.7;
  g.world.boxes.push_back(b);
  const WorldDescription back = WorldFromJson(WorldToJson(g.world));
  EXPECT_EQ(back, g.world);
}

TEST(WorldIoTest, FileRoundTrip) {
  const auto path = std::filesystem::temp_directory_path() / "canopy_world_io_test.json";
  const WorldDescription w = GenerateSharpCorner(SharpCornerParams{}, 9).world;
  SaveWorld(w, path.string());
  EXPECT_EQ(LoadWorld(path.string()), w);
  std::filesystem::remove(path);
  EXPECT_THROW(LoadWorld(path.string()), std::runtime_error);
}

void ExpectRejected(const std::string& text, const std::string& key) {
  try {
    WorldFromJson(text, "w.json");
    FAIL() << "accepted: " << text;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("w.json"), std::string::npos) << what;
    EXPECT_NE(what.find(key), std::string::npos) << what;
  }
}

TEST(WorldIoTest, RejectsBadDocumentsNamingTheKey) {
  const std::string ok = WorldToJson(WorldDescription{});
  EXPECT_NO_THROW(WorldFromJson(ok));
  ExpectRejected("{", "<document>");
  ExpectRejected(R"({"format_version": 1, "name": "x", "ground_z": 0, "bounds_min": [0,0],
      "bounds_max": [1,1], "cylinders": [], "boxes": [], "colour": 3})", "colour");
  ExpectRejected(R"({"format_version": 1, "name": "x", "ground_z": "low", "bounds_min": [0,0],
      "bounds_max": [1,1], "cylinders": [], "boxes": []})", "ground_z");
  ExpectRejected(R"({"format_version": 1, "name": "x", "ground_z": 0, "bounds_min": [0,0],
      "bounds_max": [1,1], "cylinders": [{"id": 0, "kind": "tree", "center": [0,0],
      "radius": -1, "height": 2}], "boxes": []})", "radius");
  ExpectRejected(R"({"format_version": 2, "name": "x", "ground_z": 0, "bounds_min": [0,0],
      "bounds_max": [1,1], "cylinders": [], "boxes": []})", "format_version");
}

}  // namespace
}  // namespace canopy::world_gen
