#include "terrain/generators.h"

#include "common/hash.h"
#include "common/units.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

namespace travsim::terrain {
namespace {

// All randomness in terrains comes from splitmix64 (common/hash.h): tiny, portable and well mixed.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(mix64(seed ^ 0x7472617673696dULL)) {}
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t next() { return mix64(state_++); }
  std::uint64_t state_;
};

// Lattice value in [-1, 1] for value noise, a pure function of its arguments.
double latticeValue(std::uint64_t seed, int octave, std::int64_t ix, std::int64_t iy) {
  std::uint64_t h = mix64(seed ^ (static_cast<std::uint64_t>(octave) << 56));
  h = mix64(h ^ static_cast<std::uint64_t>(ix));
  h = mix64(h ^ static_cast<std::uint64_t>(iy));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

double valueNoise(std::uint64_t seed, int octave, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = fade(x - fx), ty = fade(y - fy);
  const double v00 = latticeValue(seed, octave, ix, iy), v10 = latticeValue(seed, octave, ix + 1, iy);
  const double v01 = latticeValue(seed, octave, ix, iy + 1);
  const double v11 = latticeValue(seed, octave, ix + 1, iy + 1);
  return (1 - ty) * ((1 - tx) * v00 + tx * v10) + ty * ((1 - tx) * v01 + tx * v11);
}

// Fractal value noise normalised to [-1, 1].
double fractalNoise(std::uint64_t seed, int octaves, double wavelength_m, double x, double y) {
  double sum = 0, norm = 0, amp = 1, wl = wavelength_m;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(seed, o, x / wl, y / wl);
    norm += amp;
    amp *= 0.5;
    wl *= 0.5;
  }
  return sum / norm;
}

[[noreturn]] void bad(const GeneratorParams& p, const std::string& what) {
  throw TerrainError("terrain generator '" + terrainKindName(p.kind) + "': " + what);
}

void requireRange(const GeneratorParams& p, const char* name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi) || !std::isfinite(v)) {
    std::ostringstream msg;
    msg << name << " must be in [" << lo << ", " << hi << "], got " << v;
    bad(p, msg.str());
  }
}

double amplitudeOf(const GeneratorParams& p) {
  return p.amplitude_m.value_or(p.kind == TerrainKind::Rough ? 0.05 : 0.10);
}

// Everything a grid generator needs: geometry plus a coordinate along the feature axis per cell.
struct Canvas {
  GridGeometry g;
  Grid h;
  double along(const GeneratorParams& p, int row, int col) const {
    return p.axis == 'x' ? g.cellCenterX(col) : g.cellCenterY(row);
  }
  double extentAlong(const GeneratorParams& p) const {
    return p.axis == 'x' ? g.widthM() : g.heightM();
  }
  template <typename F>
  void profile(const GeneratorParams& p, F height_at) {
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) h(r, c) = static_cast<float>(p.base_m + height_at(along(p, r, c)));
  }
};

// Adds Gaussian bumps (sign +1) or holes (sign -1) at seeded positions.
void addGaussians(Canvas& cv, const GeneratorParams& p, double sign, double x0, double x1, Rng& rng) {
  const double area = (x1 - x0) * cv.g.heightM();
  const auto count = static_cast<std::int64_t>(std::llround(p.density_per_m2 * area));
  const double amp = amplitudeOf(p), sigma = p.radius_m, res = cv.g.resolution_m;
  for (std::int64_t i = 0; i < count; ++i) {
    const double cx = rng.uniform(x0, x1), cy = rng.uniform(0, cv.g.heightM());
    // 3 sigma holds 99 % of the bump; cells beyond it are left as they are.
    const int c_lo = std::max(0, static_cast<int>((cx - 3 * sigma) / res));
    const int c_hi = std::min(cv.g.cols - 1, static_cast<int>((cx + 3 * sigma) / res));
    const int r_lo = std::max(0, static_cast<int>(cv.g.rows - (cy + 3 * sigma) / res));
    const int r_hi = std::min(cv.g.rows - 1, static_cast<int>(cv.g.rows - (cy - 3 * sigma) / res));
    for (int r = r_lo; r <= r_hi; ++r)
      for (int c = c_lo; c <= c_hi; ++c) {
        const double dx = cv.g.cellCenterX(c) - cx, dy = cv.g.cellCenterY(r) - cy;
        cv.h(r, c) += static_cast<float>(sign * amp * std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma)));
      }
  }
}

void addRough(Canvas& cv, const GeneratorParams& p, double x0, double x1, double amp) {
  for (int r = 0; r < cv.g.rows; ++r)
    for (int c = 0; c < cv.g.cols; ++c) {
      const double x = cv.g.cellCenterX(c), y = cv.g.cellCenterY(r);
      if (x < x0 || x >= x1) continue;
      cv.h(r, c) += static_cast<float>(amp * fractalNoise(p.seed, p.octaves, p.wavelength_m, x, y));
    }
}

// Flat-topped boxes (random yaw) and cylinders standing on the ground below them.
void addRocks(Canvas& cv, const GeneratorParams& p, double x0, double x1, Rng& rng) {
  const double area = (x1 - x0) * cv.g.heightM();
  const auto count = static_cast<std::int64_t>(std::llround(p.rock_density_per_m2 * area));
  const double res = cv.g.resolution_m;
  for (std::int64_t i = 0; i < count; ++i) {
    const double cx = rng.uniform(x0, x1), cy = rng.uniform(0, cv.g.heightM());
    const double size = rng.uniform(p.rock_min_size_m, p.rock_max_size_m);
    const double height = rng.uniform(p.rock_min_height_m, p.rock_max_height_m);
    const bool is_box = rng.uniform() < 0.5;
    const double yaw = rng.uniform(0, kPi);
    const double reach = size * 0.75;  // half-diagonal of the box, >= cylinder radius
    const int c_lo = std::max(0, static_cast<int>((cx - reach) / res));
    const int c_hi = std::min(cv.g.cols - 1, static_cast<int>((cx + reach) / res));
    const int r_lo = std::max(0, static_cast<int>(cv.g.rows - (cy + reach) / res));
    const int r_hi = std::min(cv.g.rows - 1, static_cast<int>(cv.g.rows - (cy - reach) / res));
    // The rock stands on the lowest ground it covers, so its top is level.
    float ground = std::numeric_limits<float>::infinity();
    std::vector<std::pair<int, int>> cells;
    for (int r = r_lo; r <= r_hi; ++r)
      for (int c = c_lo; c <= c_hi; ++c) {
        const double dx = cv.g.cellCenterX(c) - cx, dy = cv.g.cellCenterY(r) - cy;
        bool inside;
        if (is_box) {
          const double u = std::cos(yaw) * dx + std::sin(yaw) * dy;
          const double v = -std::sin(yaw) * dx + std::cos(yaw) * dy;
          inside = std::abs(u) <= size / 2 && std::abs(v) <= size / 2;
        } else {
          inside = dx * dx + dy * dy <= size * size / 4;
        }
        if (!inside) continue;
        cells.emplace_back(r, c);
        ground = std::min(ground, cv.h(r, c));
      }
    const float top = static_cast<float>(ground + height);
    for (auto [r, c] : cells) cv.h(r, c) = std::max(cv.h(r, c), top);
  }
}

// The course: linear pieces along x plus 2-D patches, built once so that the documentation and the
// heights come from the same table.
struct CoursePiece {
  double x0, x1, h0, slope;  // h(x) = h0 + slope * (x - x0) on [x0, x1)
};
struct CoursePatch {
  double x0, x1;
  enum { Rough, Rocks } what;
};
struct Course {
  std::vector<CoursePiece> pieces;
  std::vector<CoursePatch> patches;
  std::vector<std::string> docs;
  double x = 0, h = 0;

  void note(double from, const std::string& what) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(2);
    s << from << "-" << x << " m: " << what;
    docs.push_back(s.str());
  }
  void flat(double len, const std::string& what = "") {
    pieces.push_back({x, x + len, h, 0});
    const double from = x;
    x += len;
    if (!what.empty()) note(from, what);
  }
  void step(double dh) { h += dh; }
  void ramp(double deg, double run) {
    const double s = std::tan(deg * kPi / 180);
    pieces.push_back({x, x + run, h, s});
    x += run;
    h += s * run;
  }
  void ditch(double width, double depth) {
    pieces.push_back({x, x + width, h - depth, 0});
    x += width;
  }
};

const Course& theCourse() {
  static const Course course = [] {
    Course c;
    c.flat(3.0, "flat start");
    double f = c.x;
    c.step(0.05), c.flat(2.0), c.note(f, "step up 0.05 m, then level");
    f = c.x, c.step(0.10), c.flat(2.0), c.note(f, "step up 0.10 m (to 0.15 m), then level");
    f = c.x, c.step(-0.15), c.flat(2.0), c.note(f, "step down 0.15 m to the base, then level");
    f = c.x, c.ramp(10, 2.0), c.flat(1.5), c.ramp(-10, 2.0), c.flat(2.0);
    c.note(f, "10 deg ramp up (2.0 m run), 1.5 m plateau, 10 deg down, level");
    f = c.x, c.ramp(20, 1.5), c.flat(1.5), c.ramp(-20, 1.5), c.flat(2.0);
    c.note(f, "20 deg ramp up (1.5 m run), 1.5 m plateau, 20 deg down, level");
    f = c.x, c.ditch(0.20, 0.10), c.flat(2.0), c.note(f, "ditch 0.20 m wide, 0.10 m deep, level");
    f = c.x, c.ditch(0.40, 0.20), c.flat(2.0), c.note(f, "ditch 0.40 m wide, 0.20 m deep, level");
    f = c.x;
    for (int i = 0; i < 3; ++i) {
      c.step(0.05), c.flat(0.10), c.step(-0.05), c.flat(0.40);
    }
    c.flat(1.5), c.note(f, "three bars 0.05 m high, 0.10 m wide, 0.50 m apart, level");
    f = c.x;
    for (int i = 0; i < 4; ++i) c.step(0.12), c.flat(0.30);
    c.flat(1.5), c.step(-0.48), c.flat(2.0);
    c.note(f, "stairs: 4 risers of 0.12 m, 0.30 m treads, 1.5 m landing, 0.48 m drop, level");
    f = c.x, c.ramp(30, 1.0), c.flat(1.5), c.step(-std::tan(30 * kPi / 180)), c.flat(2.0);
    c.note(f, "30 deg ramp up (1.0 m run), 1.5 m plateau, drop back to the base, level");
    f = c.x, c.flat(4.0), c.patches.push_back({f, c.x, CoursePatch::Rough});
    c.note(f, "rough ground: fractal noise, peak 0.05 m, 1.0 m wavelength");
    c.flat(1.0);
    f = c.x, c.flat(4.0), c.patches.push_back({f, c.x, CoursePatch::Rocks});
    c.note(f, "rocks: boxes and cylinders 0.03-0.15 m high, 0.10-0.40 m across, 1 per m2");
    c.flat(3.0, "flat finish");
    return c;
  }();
  return course;
}

constexpr double kCourseWidthM = 4.0;

void generateCourse(Canvas& cv, const GeneratorParams& p) {
  const Course& course = theCourse();
  for (int c = 0; c < cv.g.cols; ++c) {
    const double x = cv.g.cellCenterX(c);
    double h = course.h;
    for (const CoursePiece& piece : course.pieces)
      if (x >= piece.x0 && x < piece.x1) {
        h = piece.h0 + piece.slope * (x - piece.x0);
        break;
      }
    for (int r = 0; r < cv.g.rows; ++r) cv.h(r, c) = static_cast<float>(p.base_m + h);
  }
  GeneratorParams patch = p;
  patch.wavelength_m = 1.0;
  patch.octaves = 4;
  patch.rock_min_height_m = 0.03, patch.rock_max_height_m = 0.15;
  patch.rock_min_size_m = 0.10, patch.rock_max_size_m = 0.40, patch.rock_density_per_m2 = 1.0;
  Rng rng(p.seed);
  for (const CoursePatch& pa : course.patches) {
    if (pa.what == CoursePatch::Rough) addRough(cv, patch, pa.x0, pa.x1, 0.05);
    if (pa.what == CoursePatch::Rocks) addRocks(cv, patch, pa.x0, pa.x1, rng);
  }
}

// Ground for campaigns: every outcome should be common for wheeled robots of ~0.6 m.
void generateMixed(Canvas& cv, const GeneratorParams& p, Rng& rng) {
  const double w = cv.g.widthM(), h = cv.g.heightM(), area = w * h;
  addRough(cv, [&] {
    GeneratorParams q = p;
    q.wavelength_m = 2.0, q.octaves = 4;
    return q;
  }(), 0, w, 0.03);
  const auto plateaus = static_cast<int>(std::llround(0.06 * area));
  for (int i = 0; i < plateaus; ++i) {
    const double cx = rng.uniform(0, w), cy = rng.uniform(0, h);
    const double sx = rng.uniform(1.0, 3.0), sy = rng.uniform(1.0, 3.0), rise = rng.uniform(0.05, 0.5);
    for (int r = 0; r < cv.g.rows; ++r)
      for (int c = 0; c < cv.g.cols; ++c)
        if (std::abs(cv.g.cellCenterX(c) - cx) <= sx / 2 && std::abs(cv.g.cellCenterY(r) - cy) <= sy / 2)
          cv.h(r, c) += static_cast<float>(rise);
  }
  GeneratorParams hills = p;
  const auto count = static_cast<int>(std::llround(0.04 * area));
  for (int i = 0; i < count; ++i) {
    hills.amplitude_m = rng.uniform(0.3, 1.2);
    hills.radius_m = rng.uniform(0.5, 1.5);
    hills.density_per_m2 = 1.0 / area;  // exactly one hill per call
    addGaussians(cv, hills, +1, 0, w, rng);
  }
  GeneratorParams rocks = p;
  rocks.rock_min_height_m = 0.05, rocks.rock_max_height_m = 0.35;
  rocks.rock_min_size_m = 0.15, rocks.rock_max_size_m = 0.6, rocks.rock_density_per_m2 = 0.15;
  addRocks(cv, rocks, 0, w, rng);
}

// The arena: a 40 x 40 m course on which robots of different capability take different routes, in
// the spirit of the traversability paper's DEM. Fixed layout (x east, y north, m), seeded rubble:
// - a cliff: the ground east of x = 36 is a plateau 1.5 m up behind a vertical face;
// - a fenced enclosure x 14..26, y 14..26 (walls 0.1 m thick, 1.0 m high) whose only way in is a
//   1.3 m gap in the south wall at x 19.35..20.65;
// - terraces south (y 2..11): the ground steps up 0.25, 0.30 and 0.35 m at x = 20, 24 and 28, then
//   drops 0.9 m at x = 32; the top terrace also descends north by a 12 deg ramp (x 28..32, y 11..15.2),
//   so a robot that cannot climb the steps reaches it the long way round;
// - ridges south-west: 12 deg (x 2..7) and 25 deg (x 8..12) ramps rising north over y 4..10 to a
//   plateau (1.3 and 2.8 m up) and down again over y 12..18;
// - rubble north-west: x 3..12, y 27..37, rocks 0.05..0.25 m, 1.2 per m2;
// - everywhere else rough ground (0.02 m).
void generateArena(Canvas& cv, const GeneratorParams& p, Rng& rng) {
  GeneratorParams rough = p;
  rough.wavelength_m = 1.5, rough.octaves = 4;
  addRough(cv, rough, 0, cv.g.widthM(), 0.02);
  for (int r = 0; r < cv.g.rows; ++r)
    for (int c = 0; c < cv.g.cols; ++c) {
      const double x = cv.g.cellCenterX(c), y = cv.g.cellCenterY(r);
      double add = 0;
      if (x >= 36.0) add = 1.5;
      const bool in_x = x >= 14.0 && x <= 26.0, in_y = y >= 14.0 && y <= 26.0;
      const bool wall_x = in_y && (std::abs(x - 14.05) <= 0.05 || std::abs(x - 25.95) <= 0.05);
      const bool wall_y = in_x && (std::abs(y - 25.95) <= 0.05 || (std::abs(y - 14.05) <= 0.05 && (x < 19.35 || x > 20.65)));
      if (wall_x || wall_y) add = 1.0;
      if (y >= 2.0 && y <= 11.0 && x >= 20.0 && x < 32.0) add = x < 24.0 ? 0.25 : x < 28.0 ? 0.55 : 0.90;
      if (y > 11.0 && x >= 28.0 && x < 32.0) add = std::max(0.0, 0.90 - std::tan(12 * kPi / 180) * (y - 11.0));
      for (const auto [x0, x1, deg] : {std::array<double, 3>{2.0, 7.0, 12.0}, std::array<double, 3>{8.0, 12.0, 25.0}})
        if (x >= x0 && x <= x1 && y >= 4.0 && y <= 18.0)  // up 4..10, a plateau to 12, down to 18
          add = std::tan(deg * kPi / 180) * std::min({y - 4.0, 6.0, 18.0 - y});
      cv.h(r, c) += static_cast<float>(add);
    }
  GeneratorParams rubble = p;
  rubble.rock_min_height_m = 0.05, rubble.rock_max_height_m = 0.25;
  rubble.rock_min_size_m = 0.15, rubble.rock_max_size_m = 0.5, rubble.rock_density_per_m2 = 1.2;
  // addRocks scatters over the whole height of the terrain; keep only the rubble field's rocks.
  Canvas field = cv;
  addRocks(field, rubble, 3.0, 12.0, rng);
  for (int r = 0; r < cv.g.rows; ++r)
    for (int c = 0; c < cv.g.cols; ++c) {
      const double y = cv.g.cellCenterY(r);
      if (y >= 27.0 && y <= 37.0) cv.h(r, c) = field.h(r, c);
    }
}

void validate(const GeneratorParams& p) {
  if (p.axis != 'x' && p.axis != 'y') bad(p, std::string("axis must be x or y, got '") + p.axis + "'");
  requireRange(p, "resolution_m", p.resolution_m, 1e-4, 1e4);
  if (p.kind != TerrainKind::Course && p.kind != TerrainKind::Arena) {
    requireRange(p, "size x (m)", p.size_x_m, p.resolution_m, 1e7);
    requireRange(p, "size y (m)", p.size_y_m, p.resolution_m, 1e7);
  }
  requireRange(p, "base_m", p.base_m, -1e4, 1e4);
  if (p.at_m) requireRange(p, "at_m", *p.at_m, -1e7, 1e7);
  switch (p.kind) {
    case TerrainKind::Ramp:
      requireRange(p, "slope_deg", p.slope_deg, -85, 85);
      if (p.ramp_length_m) requireRange(p, "ramp_length_m", *p.ramp_length_m, 0, 1e7);
      break;
    case TerrainKind::Step: requireRange(p, "step_height_m", p.step_height_m, -100, 100); break;
    case TerrainKind::Stairs:
      requireRange(p, "rise_m", p.rise_m, 0, 10);
      requireRange(p, "run_m", p.run_m, p.resolution_m, 100);
      if (p.stair_count < 1 || p.stair_count > 10000) bad(p, "stair count must be in [1, 10000]");
      break;
    case TerrainKind::Ditch:
      requireRange(p, "ditch_width_m", p.ditch_width_m, 0, 1e4);
      requireRange(p, "ditch_depth_m", p.ditch_depth_m, 0, 1e3);
      break;
    case TerrainKind::Bars:
      requireRange(p, "bar_width_m", p.bar_width_m, p.resolution_m, 1e3);
      requireRange(p, "bar_height_m", p.bar_height_m, -100, 100);
      requireRange(p, "bar_spacing_m", p.bar_spacing_m, p.bar_width_m, 1e4);
      break;
    case TerrainKind::Bumps:
    case TerrainKind::Holes:
      requireRange(p, "amplitude_m", amplitudeOf(p), 0, 100);
      requireRange(p, "radius_m", p.radius_m, p.resolution_m, 1e3);
      requireRange(p, "density_per_m2", p.density_per_m2, 0, 100);
      break;
    case TerrainKind::Rough:
      requireRange(p, "amplitude_m", amplitudeOf(p), 0, 100);
      requireRange(p, "wavelength_m", p.wavelength_m, 2 * p.resolution_m, 1e5);
      if (p.octaves < 1 || p.octaves > 16) bad(p, "octaves must be in [1, 16]");
      break;
    case TerrainKind::Rocks:
      requireRange(p, "rock_min_height_m", p.rock_min_height_m, 0, 100);
      requireRange(p, "rock_max_height_m", p.rock_max_height_m, p.rock_min_height_m, 100);
      requireRange(p, "rock_min_size_m", p.rock_min_size_m, p.resolution_m, 100);
      requireRange(p, "rock_max_size_m", p.rock_max_size_m, p.rock_min_size_m, 100);
      requireRange(p, "rock_density_per_m2", p.rock_density_per_m2, 0, 100);
      break;
    default: break;
  }
}

}  // namespace

const std::vector<TerrainKind>& allTerrainKinds() {
  static const std::vector<TerrainKind> kinds{
      TerrainKind::Flat,  TerrainKind::Ramp,  TerrainKind::Step,  TerrainKind::Stairs,
      TerrainKind::Ditch, TerrainKind::Bars,  TerrainKind::Bumps, TerrainKind::Holes,
      TerrainKind::Rough, TerrainKind::Rocks, TerrainKind::Mixed, TerrainKind::Course, TerrainKind::Arena};
  return kinds;
}

std::string terrainKindName(TerrainKind kind) {
  switch (kind) {
    case TerrainKind::Flat: return "flat";
    case TerrainKind::Ramp: return "ramp";
    case TerrainKind::Step: return "step";
    case TerrainKind::Stairs: return "stairs";
    case TerrainKind::Ditch: return "ditch";
    case TerrainKind::Bars: return "bars";
    case TerrainKind::Bumps: return "bumps";
    case TerrainKind::Holes: return "holes";
    case TerrainKind::Rough: return "rough";
    case TerrainKind::Rocks: return "rocks";
    case TerrainKind::Mixed: return "mixed";
    case TerrainKind::Course: return "course";
    case TerrainKind::Arena: return "arena";
  }
  return "?";
}

TerrainKind parseTerrainKind(const std::string& name) {
  std::string valid;
  for (TerrainKind k : allTerrainKinds()) {
    if (terrainKindName(k) == name) return k;
    valid += (valid.empty() ? "" : ", ") + terrainKindName(k);
  }
  throw TerrainError("unknown terrain kind '" + name + "' (valid: " + valid + ")");
}

std::string terrainKindHelp(TerrainKind kind) {
  switch (kind) {
    case TerrainKind::Flat: return "level ground at --base-m";
    case TerrainKind::Ramp:
      return "incline of --slope-deg rising along --axis from --at-m (default 0) for --ramp-length-m "
             "(default: to the edge), then a plateau";
    case TerrainKind::Step: return "edge of --step-height-m at --at-m (default: middle) across --axis";
    case TerrainKind::Stairs:
      return "--count risers of --rise-m with --run-m treads from --at-m (default: middle), then a "
             "landing";
    case TerrainKind::Ditch:
      return "trench --ditch-width-m wide and --ditch-depth-m deep from --at-m (default: middle)";
    case TerrainKind::Bars:
      return "bars --bar-width-m wide, --bar-height-m high, every --bar-spacing-m from --at-m "
             "(default: middle) to the edge";
    case TerrainKind::Bumps:
      return "Gaussian bumps: --amplitude-m (0.10) peak, --radius-m sigma, --density per m2, seeded";
    case TerrainKind::Holes: return "Gaussian holes: like bumps, downward";
    case TerrainKind::Rough:
      return "fractal value noise: --amplitude-m (0.05) peak, --wavelength-m coarsest, --octaves, "
             "seeded";
    case TerrainKind::Rocks:
      return "flat-topped boxes and cylinders: --rock-height-m MIN,MAX, --rock-size-m MIN,MAX, "
             "--rock-density per m2, seeded";
    case TerrainKind::Mixed:
      return "campaign ground, seeded: rough base (0.03 m), plateaus with 0.05-0.5 m step edges, Gaussian "
             "hills 0.3-1.2 m high (slopes up to ~55 deg), rocks 0.05-0.35 m; about 0.06 plateaus, 0.04 "
             "hills and 0.15 rocks per m2";
    case TerrainKind::Course:
      return "the fixed regression course (segments of increasing difficulty along +x; size fixed)";
    case TerrainKind::Arena:
      return "the robot-comparison arena, 40 x 40 m (size fixed): a 1.5 m cliff east of x = 36, a fenced enclosure "
             "(x, y 14..26) entered through a 1.3 m gap in its south wall, terraces of 0.25/0.30/0.35 m and a 0.9 m drop "
             "(y 2..11; the top one also reached by a 12 deg ramp from the north, x 28..32), ridges with 12 and 25 deg ramps (south-west), seeded rubble 0.05-0.25 m (north-west), rough ground";
  }
  return "";
}

std::array<double, 2> courseSizeM() { return {theCourse().x, kCourseWidthM}; }

std::vector<std::string> courseSegments() { return theCourse().docs; }

std::string describeGenerator(const GeneratorParams& p) {
  std::ostringstream s;
  s << "kind=" << terrainKindName(p.kind) << " resolution_m=" << p.resolution_m;
  if (p.kind != TerrainKind::Course && p.kind != TerrainKind::Arena) s << " size_m=" << p.size_x_m << "," << p.size_y_m;
  s << " base_m=" << p.base_m;
  const bool has_axis = p.kind == TerrainKind::Ramp || p.kind == TerrainKind::Step ||
                        p.kind == TerrainKind::Stairs || p.kind == TerrainKind::Ditch ||
                        p.kind == TerrainKind::Bars;
  if (has_axis) {
    s << " axis=" << p.axis;
    if (p.at_m) s << " at_m=" << *p.at_m;
  }
  switch (p.kind) {
    case TerrainKind::Ramp:
      s << " slope_deg=" << p.slope_deg;
      if (p.ramp_length_m) s << " ramp_length_m=" << *p.ramp_length_m;
      break;
    case TerrainKind::Step: s << " step_height_m=" << p.step_height_m; break;
    case TerrainKind::Stairs:
      s << " rise_m=" << p.rise_m << " run_m=" << p.run_m << " count=" << p.stair_count;
      break;
    case TerrainKind::Ditch: s << " ditch_width_m=" << p.ditch_width_m << " ditch_depth_m=" << p.ditch_depth_m; break;
    case TerrainKind::Bars:
      s << " bar_width_m=" << p.bar_width_m << " bar_height_m=" << p.bar_height_m
        << " bar_spacing_m=" << p.bar_spacing_m;
      break;
    case TerrainKind::Bumps:
    case TerrainKind::Holes:
      s << " amplitude_m=" << amplitudeOf(p) << " radius_m=" << p.radius_m
        << " density_per_m2=" << p.density_per_m2;
      break;
    case TerrainKind::Rough:
      s << " amplitude_m=" << amplitudeOf(p) << " wavelength_m=" << p.wavelength_m
        << " octaves=" << p.octaves;
      break;
    case TerrainKind::Rocks:
      s << " rock_height_m=" << p.rock_min_height_m << "," << p.rock_max_height_m
        << " rock_size_m=" << p.rock_min_size_m << "," << p.rock_max_size_m
        << " rock_density_per_m2=" << p.rock_density_per_m2;
      break;
    default: break;
  }
  s << " seed=" << p.seed;
  return s.str();
}

Heightmap generateTerrain(const GeneratorParams& params) {
  validate(params);
  GeneratorParams p = params;
  if (p.kind == TerrainKind::Course) {
    const auto size = courseSizeM();
    p.size_x_m = size[0];
    p.size_y_m = size[1];
  }
  if (p.kind == TerrainKind::Arena) p.size_x_m = p.size_y_m = kArenaSizeM;
  const double cells_x = std::round(p.size_x_m / p.resolution_m);
  const double cells_y = std::round(p.size_y_m / p.resolution_m);
  if (cells_x * cells_y > static_cast<double>(kMaxCells)) {
    std::ostringstream msg;
    msg << p.size_x_m << " x " << p.size_y_m << " m at " << p.resolution_m << " m is " << cells_y
        << " x " << cells_x << " cells, over the limit of " << kMaxCells << " cells";
    bad(p, msg.str());
  }
  Canvas cv;
  cv.g = localGeometry(static_cast<int>(cells_y), static_cast<int>(cells_x), p.resolution_m);
  cv.h.setConstant(cv.g.rows, cv.g.cols, static_cast<float>(p.base_m));
  const double mid = 0.5 * cv.extentAlong(p);
  const double at = p.at_m.value_or(p.kind == TerrainKind::Ramp ? 0.0 : mid);
  Rng rng(p.seed);

  switch (p.kind) {
    case TerrainKind::Flat: break;
    case TerrainKind::Ramp: {
      const double s = std::tan(p.slope_deg * kPi / 180);
      const double len = p.ramp_length_m.value_or(1e300);
      cv.profile(p, [&](double u) { return s * std::clamp(u - at, 0.0, len); });
      break;
    }
    case TerrainKind::Step:
      cv.profile(p, [&](double u) { return u >= at ? p.step_height_m : 0.0; });
      break;
    case TerrainKind::Stairs:
      cv.profile(p, [&](double u) {
        if (u < at) return 0.0;
        const double k = std::floor((u - at) / p.run_m) + 1;
        return p.rise_m * std::min<double>(k, p.stair_count);
      });
      break;
    case TerrainKind::Ditch:
      cv.profile(p, [&](double u) { return (u >= at && u < at + p.ditch_width_m) ? -p.ditch_depth_m : 0.0; });
      break;
    case TerrainKind::Bars:
      cv.profile(p, [&](double u) {
        if (u < at) return 0.0;
        return std::fmod(u - at, p.bar_spacing_m) < p.bar_width_m ? p.bar_height_m : 0.0;
      });
      break;
    case TerrainKind::Bumps: addGaussians(cv, p, +1, 0, cv.g.widthM(), rng); break;
    case TerrainKind::Holes: addGaussians(cv, p, -1, 0, cv.g.widthM(), rng); break;
    case TerrainKind::Rough: addRough(cv, p, 0, cv.g.widthM(), amplitudeOf(p)); break;
    case TerrainKind::Rocks: addRocks(cv, p, 0, cv.g.widthM(), rng); break;
    case TerrainKind::Mixed: generateMixed(cv, p, rng); break;
    case TerrainKind::Course: generateCourse(cv, p); break;
    case TerrainKind::Arena: generateArena(cv, p, rng); break;
  }

  Heightmap map;
  map.geometry = cv.g;
  map.elevation_m = std::move(cv.h);
  map.metadata["TRAVSIM_GENERATOR"] = describeGenerator(p);
  map.metadata["TRAVSIM_SEED"] = std::to_string(p.seed);
  return map;
}

}  // namespace travsim::terrain
