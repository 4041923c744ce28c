// Geometric traversability labels (the TRADR thesis method): per cell, a least-squares plane through
// the 13 nearest cells — the cell, its 4 edge and 4 corner neighbours, and the 4 cells two steps away
// along the axes — gives the slope angle phi = atan(|grad z|). Then
//   phi < traversable_rad              -> 1   (traversable)
//   phi > untraversable_rad            -> 0   (not traversable)
//   otherwise, or fewer than 6 known points, or the cell itself unknown -> NaN (unknown)
// Unknown neighbours and neighbours beyond the border are left out of the fit.
#pragma once

#include "terrain/heightmap.h"

namespace travsim::terrain {

struct GeometricLabelParams {
  double traversable_rad = 0.5;
  double untraversable_rad = 0.8;
};

struct GeometricLabels {
  Grid slope_rad;  ///< fitted slope angle per cell, NaN where unknown
  Grid label;      ///< 1 traversable, 0 not, NaN unknown
};

/// Throws TerrainError unless 0 <= traversable_rad <= untraversable_rad <= pi/2.
GeometricLabels geometricLabels(const Heightmap& map, const GeometricLabelParams& params = {});

}  // namespace travsim::terrain
