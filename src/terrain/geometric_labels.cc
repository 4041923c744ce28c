#include "terrain/geometric_labels.h"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <sstream>

namespace travsim::terrain {
namespace {

// (drow, dcol) of the 13 nearest cells; symmetric, so sums of x, y and x*y vanish on a full stencil.
constexpr int kStencil[13][2] = {{0, 0},  {-1, 0},  {1, 0},  {0, -1}, {0, 1}, {-1, -1}, {-1, 1},
                                 {1, -1}, {1, 1},   {-2, 0}, {2, 0},  {0, -2}, {0, 2}};
// Sum of squared offsets along one axis over the full stencil: 2*1 + 4*1 + 2*4.
constexpr double kSumSq = 14.0;
constexpr int kMinPoints = 6;

}  // namespace

GeometricLabels geometricLabels(const Heightmap& map, const GeometricLabelParams& params) {
  constexpr double kHalfPi = 1.57079632679489661923;
  if (!(params.traversable_rad >= 0 && params.traversable_rad <= params.untraversable_rad &&
        params.untraversable_rad <= kHalfPi)) {
    std::ostringstream msg;
    msg << "slope thresholds must satisfy 0 <= traversable (" << params.traversable_rad
        << ") <= untraversable (" << params.untraversable_rad << ") <= pi/2 rad";
    throw TerrainError(msg.str());
  }
  const int rows = map.rows(), cols = map.cols();
  const double res = map.resolution();
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  GeometricLabels out;
  out.slope_rad.setConstant(rows, cols, kNaN);
  out.label.setConstant(rows, cols, kNaN);
  const Grid& z = map.elevation_m;

  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (std::isnan(z(r, c))) continue;
      double gx, gy;  // dz/dx (east), dz/dy (north) in m/m
      const bool interior = r >= 2 && c >= 2 && r < rows - 2 && c < cols - 2;
      bool full = interior;
      double sxz = 0, syz = 0;
      if (interior) {
        for (const auto& o : kStencil) {
          const float v = z(r + o[0], c + o[1]);
          if (std::isnan(v)) {
            full = false;
            break;
          }
          sxz += o[1] * static_cast<double>(v);
          syz += -o[0] * static_cast<double>(v);  // rows grow southward
        }
      }
      if (full) {
        gx = sxz / (kSumSq * res);
        gy = syz / (kSumSq * res);
      } else {
        double sxx = 0, sxy = 0, syy = 0, sx = 0, sy = 0, sz = 0;
        int n = 0;
        sxz = syz = 0;
        for (const auto& o : kStencil) {
          const int rr = r + o[0], cc = c + o[1];
          if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
          const double v = z(rr, cc);
          if (std::isnan(v)) continue;
          const double x = o[1], y = -o[0];
          sxx += x * x, sxy += x * y, syy += y * y, sx += x, sy += y;
          sxz += x * v, syz += y * v, sz += v;
          ++n;
        }
        if (n < kMinPoints) continue;
        Eigen::Matrix3d A;
        A << sxx, sxy, sx, sxy, syy, sy, sx, sy, n;
        const Eigen::Vector3d coef = A.ldlt().solve(Eigen::Vector3d(sxz, syz, sz));
        gx = coef[0] / res;
        gy = coef[1] / res;
      }
      const double phi = std::atan(std::sqrt(gx * gx + gy * gy));
      out.slope_rad(r, c) = static_cast<float>(phi);
      if (phi < params.traversable_rad) out.label(r, c) = 1.0f;
      else if (phi > params.untraversable_rad) out.label(r, c) = 0.0f;
    }
  }
  return out;
}

}  // namespace travsim::terrain
