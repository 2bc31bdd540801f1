#include "render/hud.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/check.h"

namespace canopy::render {
namespace {

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

}  // namespace

void DrawHud(const HudInfo& hud, Image* image, double font_scale) {
  CANOPY_REQUIRE(image != nullptr, "image is null");
  CANOPY_REQUIRE(image->width > 0 && image->height > 0 &&
                     image->rgb.size() == static_cast<size_t>(image->width) * image->height * 3,
                 "image of " << image->width << " x " << image->height << " is empty or inconsistent");
  // Draw in place on the RGB bytes (colours below are given as RGB).
  cv::Mat mat(image->height, image->width, CV_8UC3, image->rgb.data());
  const double scale = font_scale > 0.0 ? font_scale : std::max(0.4, image->height / 1000.0);
  std::vector<std::string> lines;
  lines.push_back(Format("t = %.2f s", hud.sim_time));
  if (hud.speed) lines.push_back(Format("speed = %.2f m/s", *hud.speed));
  if (hud.e_dist) lines.push_back(Format("e_dist = %.3f m", *hud.e_dist));
  if (hud.overlap_rate) lines.push_back(Format("FOV overlap = %.1f %%", 100.0 * *hud.overlap_rate));
  if (!hud.state.empty()) lines.push_back(hud.state);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const int thickness = std::max(1, static_cast<int>(scale * 2.0 + 0.5));
  int baseline = 0;
  const cv::Size line_size = cv::getTextSize("Ag", font, scale, thickness, &baseline);
  const int line_height = line_size.height + baseline + 6;
  int panel_width = 0;
  for (const std::string& line : lines) {
    panel_width = std::max(panel_width, cv::getTextSize(line, font, scale, thickness, &baseline).width);
  }
  const int pad = 8;
  const cv::Rect panel(pad, pad, std::min(panel_width + 2 * pad, image->width - pad),
                       std::min(line_height * static_cast<int>(lines.size()) + pad,
                                image->height - pad));
  if (panel.width > 0 && panel.height > 0) {
    cv::Mat roi = mat(panel);
    cv::Mat dark(roi.size(), roi.type(), cv::Scalar(20, 20, 20));
    cv::addWeighted(roi, 0.45, dark, 0.55, 0.0, roi);
  }
  for (size_t i = 0; i < lines.size(); ++i) {
    const cv::Point origin(2 * pad, pad + line_height * static_cast<int>(i + 1) - baseline - 2);
    cv::putText(mat, lines[i], origin, font, scale, cv::Scalar(255, 255, 255), thickness,
                cv::LINE_AA);
  }
}

}  // namespace canopy::render
