// Figures of maps, terrains and paths as PNG (OpenCV): what a report or a reader's eye needs.
#pragma once

#include "label/maps.h"
#include "terrain/heightmap.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace travsim::label {

/// The 8 maps as a 3 x 3 compass (N at the top, E right) around a hillshade of the terrain, red (0)
/// to green (1), grey = unknown, with a colour bar. Throws MapsError if the PNG cannot be written.
void writeMapsPng(const std::string& path, const TraversabilityMaps& maps, const terrain::Heightmap* terrain);

/// A hillshade of the terrain (light from the north-west, north up) with a scale bar: the PNG
/// preview of a heightmap. Throws MapsError if the PNG cannot be written.
void writeHillshadePng(const std::string& path, const terrain::Heightmap& terrain);

/// A path to draw: label and points in the terrain's local frame (m).
struct FigurePath {
  std::string label;
  std::vector<std::array<double, 2>> points;
  std::optional<std::array<int, 3>> rgb;          ///< colour; default: the next of a palette
  std::optional<std::array<double, 2>> failure_m;  ///< drawn as an X (where a replay failed)
  bool in_legend = true;
  int thickness = 3;  ///< line width in pixels
};

/// Every path in its own colour over a hillshade of the terrain, start (circle) and goal (square)
/// marked, with a legend and a scale bar. Throws MapsError if the PNG cannot be written.
void writePathsPng(const std::string& path, const terrain::Heightmap& terrain, const std::vector<FigurePath>& paths);

}  // namespace travsim::label
