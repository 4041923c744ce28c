#include "label/figures.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

namespace travsim::label {
namespace {

cv::Vec3b colourOf(float p) {  // BGR: red -> yellow -> green
  if (std::isnan(p)) return {128, 128, 128};
  const float t = std::clamp(p, 0.0f, 1.0f);
  const float r = t < 0.5f ? 1.0f : 2.0f * (1.0f - t);
  const float g = t < 0.5f ? 2.0f * t : 1.0f;
  return {static_cast<uchar>(40), static_cast<uchar>(220 * g), static_cast<uchar>(220 * r)};
}

cv::Mat hillshade(const terrain::Heightmap& t, int size) {
  const int rows = t.rows(), cols = t.cols();
  cv::Mat shade(rows, cols, CV_8UC3);
  const double res = t.resolution();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const auto at = [&](int rr, int cc) {
        rr = std::clamp(rr, 0, rows - 1), cc = std::clamp(cc, 0, cols - 1);
        const float v = t.at(rr, cc);
        return std::isnan(v) ? t.at(r, c) : v;
      };
      if (std::isnan(t.at(r, c))) {
        shade.at<cv::Vec3b>(r, c) = {128, 128, 128};
        continue;
      }
      const double dzdx = (at(r, c + 1) - at(r, c - 1)) / (2 * res), dzdy = (at(r - 1, c) - at(r + 1, c)) / (2 * res);
      // Light from the north-west, 45 deg up.
      const double nx = -dzdx, ny = -dzdy, nz = 1.0, norm = std::sqrt(nx * nx + ny * ny + nz * nz);
      const double lambert = std::max(0.0, (nx * -0.5 + ny * 0.5 + nz * 0.7071) / norm);
      const auto g = static_cast<uchar>(40 + 200 * lambert);
      shade.at<cv::Vec3b>(r, c) = {g, g, g};
    }
  cv::Mat out;
  const double s = static_cast<double>(size) / std::max(rows, cols);
  cv::resize(shade, out, cv::Size(), s, s, cv::INTER_AREA);
  return out;
}

struct HeightStatsText {
  std::string line;
};
HeightStatsText heightText(const terrain::Heightmap& t) {
  const terrain::HeightStats s = terrain::heightStats(t);
  std::ostringstream o;
  o << std::fixed << std::setprecision(2) << t.geometry.widthM() << " x " << t.geometry.heightM() << " m, heights "
    << s.min_m << " to " << s.max_m << " m";
  return {o.str()};
}

void savePng(const std::string& path, const cv::Mat& canvas) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  bool ok = false;
  try {
    ok = cv::imwrite(path, canvas);
  } catch (const cv::Exception& e) {
    throw MapsError(path + ": cannot write the PNG: " + e.what());
  }
  if (!ok) throw MapsError(path + ": cannot write the PNG");
}

}  // namespace

void writeMapsPng(const std::string& path, const TraversabilityMaps& maps, const terrain::Heightmap* terrain) {
  const int panel = 240, gap = 28, margin = 20, legend_h = 60, title_h = 24;
  const int rows = maps.geometry.rows, cols = maps.geometry.cols;
  const double scale = static_cast<double>(panel) / std::max(rows, cols);
  const int pw = std::max(1, static_cast<int>(std::lround(cols * scale))), ph = std::max(1, static_cast<int>(std::lround(rows * scale)));
  const int width = 2 * margin + 3 * pw + 2 * gap, height = 2 * margin + title_h + 3 * (ph + gap) + legend_h;
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  // Compass positions (grid row, grid col) of N, NE, E, SE, S, SW, W, NW.
  const int pos[8][2] = {{0, 1}, {0, 2}, {1, 2}, {2, 2}, {2, 1}, {2, 0}, {1, 0}, {0, 0}};
  for (int d = 0; d < terrain::kDirectionCount; ++d) {
    cv::Mat small(rows, cols, CV_8UC3);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) small.at<cv::Vec3b>(r, c) = colourOf(maps.p[d](r, c));
    cv::Mat big;
    cv::resize(small, big, cv::Size(pw, ph), 0, 0, cv::INTER_NEAREST);
    const int x = margin + pos[d][1] * (pw + gap), y = margin + title_h + gap + pos[d][0] * (ph + gap);
    big.copyTo(canvas(cv::Rect(x, y, pw, ph)));
    cv::putText(canvas, terrain::directionName(terrain::kDirections[d]), {x, y - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const int cx = margin + pw + gap, cy = margin + title_h + gap + ph + gap;
  if (terrain) {
    cv::Mat shade = hillshade(*terrain, std::max(pw, ph));
    cv::Mat fit;
    cv::resize(shade, fit, cv::Size(pw, ph), 0, 0, cv::INTER_AREA);
    fit.copyTo(canvas(cv::Rect(cx, cy, pw, ph)));
    cv::putText(canvas, "terrain", {cx, cy - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(canvas, maps.robot + ": P(success) toward each neighbour", {margin, margin + 8}, cv::FONT_HERSHEY_SIMPLEX,
              0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const int bar_y = height - legend_h + 10, bar_w = width - 2 * margin - 120;
  for (int i = 0; i < bar_w; ++i)
    cv::line(canvas, {margin + 40 + i, bar_y}, {margin + 40 + i, bar_y + 16}, cv::Scalar(colourOf(float(i) / (bar_w - 1))));
  cv::putText(canvas, "0", {margin + 25, bar_y + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(canvas, "1", {margin + 46 + bar_w, bar_y + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(canvas, {width - margin - 50, bar_y}, {width - margin - 34, bar_y + 16}, cv::Scalar(128, 128, 128), cv::FILLED);
  cv::putText(canvas, "?", {width - margin - 28, bar_y + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  savePng(path, canvas);
}

void writeHillshadePng(const std::string& path, const terrain::Heightmap& terrain) {
  writePathsPng(path, terrain, {});
}

void writePathsPng(const std::string& path, const terrain::Heightmap& terrain, const std::vector<FigurePath>& paths) {
  const int map_px = 700, margin = 30, legend_w = paths.empty() ? 0 : 190;
  cv::Mat shade = hillshade(terrain, map_px);
  const double px_per_m = shade.cols / terrain.geometry.widthM();
  cv::Mat canvas(shade.rows + 2 * margin + 30, shade.cols + 2 * margin + legend_w, CV_8UC3, cv::Scalar(255, 255, 255));
  shade.copyTo(canvas(cv::Rect(margin, margin + 20, shade.cols, shade.rows)));
  auto toPx = [&](const std::array<double, 2>& p) {
    return cv::Point(margin + static_cast<int>(std::lround(p[0] * px_per_m)),
                     margin + 20 + static_cast<int>(std::lround((terrain.geometry.heightM() - p[1]) * px_per_m)));
  };
  // Tableau-like colours (BGR), distinct on grey.
  const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                                {75, 86, 140},  {194, 119, 227}, {34, 189, 188}};
  const HeightStatsText stats = heightText(terrain);
  cv::putText(canvas, (paths.empty() ? "terrain, north up: " : "paths (local frame, north up): ") + stats.line,
              {margin, margin + 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  int legend_rows = 0;
  for (size_t i = 0; i < paths.size(); ++i) {
    const auto& rgb = paths[i].rgb;
    const cv::Scalar c = rgb ? cv::Scalar((*rgb)[2], (*rgb)[1], (*rgb)[0]) : colours[i % 8];
    std::vector<cv::Point> pts;
    for (const auto& p : paths[i].points) pts.push_back(toPx(p));
    const int th = std::max(1, paths[i].thickness), mark = 3 + 2 * th / 3;
    if (pts.size() >= 2) cv::polylines(canvas, pts, false, c, th, cv::LINE_AA);
    if (!pts.empty()) {
      cv::circle(canvas, pts.front(), mark + 1, c, cv::FILLED, cv::LINE_AA);
      cv::circle(canvas, pts.front(), mark + 1, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::rectangle(canvas, pts.back() - cv::Point(mark, mark), pts.back() + cv::Point(mark, mark), c, cv::FILLED);
      cv::rectangle(canvas, pts.back() - cv::Point(mark, mark), pts.back() + cv::Point(mark, mark), cv::Scalar(0, 0, 0), 1);
    }
    if (paths[i].failure_m) {
      const cv::Point f = toPx(*paths[i].failure_m);
      for (const cv::Scalar& col : {cv::Scalar(255, 255, 255), cv::Scalar(0, 0, 0)}) {
        const int w = col[0] > 0 ? 5 : 2;
        cv::line(canvas, f - cv::Point(8, 8), f + cv::Point(8, 8), col, w, cv::LINE_AA);
        cv::line(canvas, f + cv::Point(-8, 8), f + cv::Point(8, -8), col, w, cv::LINE_AA);
      }
    }
    if (!paths[i].in_legend) continue;
    const int ly = margin + 40 + legend_rows++ * 26, lx = margin + shade.cols + 20;
    cv::line(canvas, {lx, ly}, {lx + 30, ly}, c, 3, cv::LINE_AA);
    cv::putText(canvas, paths[i].label, {lx + 38, ly + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const int ky = margin + 40 + legend_rows * 26 + 10, kx = margin + shade.cols + 20;
  if (!paths.empty()) {
  cv::circle(canvas, {kx + 7, ky}, 6, cv::Scalar(90, 90, 90), cv::FILLED, cv::LINE_AA);
  cv::putText(canvas, "start", {kx + 38, ky + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(canvas, {kx + 1, ky + 20}, {kx + 13, ky + 32}, cv::Scalar(90, 90, 90), cv::FILLED);
  cv::putText(canvas, "goal", {kx + 38, ky + 31}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  // Scale bar: a round length near a fifth of the width.
  const double target = terrain.geometry.widthM() / 5;
  const double pow10 = std::pow(10.0, std::floor(std::log10(target)));
  const double bar_m = target / pow10 >= 5 ? 5 * pow10 : target / pow10 >= 2 ? 2 * pow10 : pow10;
  const int by = canvas.rows - 18, bx = margin;
  cv::line(canvas, {bx, by}, {bx + static_cast<int>(bar_m * px_per_m), by}, cv::Scalar(0, 0, 0), 3);
  std::ostringstream label;
  label << bar_m << " m";
  cv::putText(canvas, label.str(), {bx + static_cast<int>(bar_m * px_per_m) + 8, by + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  savePng(path, canvas);
}

}  // namespace travsim::label
