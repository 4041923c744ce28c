// travsim from Python: the library's own functions, numpy arrays in and out. The thin Python layer
// (python/travsim/__init__.py) adds the exception classes' names and small helpers; every number
// comes from here, computed by the same code the CLI runs.
#include "app/train_map.h"
#include "app/trial.h"
#include "common/units.h"
#include "label/label.h"
#include "label/pose_map.h"
#include "plan/route.h"
#include "sim/sim.h"
#include "terrain/features.h"
#include "terrain/generators.h"
#include "terrain/geometric_labels.h"
#include "terrain/raster_io.h"

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>

namespace py = pybind11;
using namespace travsim;

namespace {

using TerrainPtr = std::shared_ptr<terrain::Heightmap>;
using ModelPtr = std::shared_ptr<label::Model>;

py::object jsonToPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// Heights as a numpy view of the terrain's own row-major float32 grid (zero copy; the array keeps
// the terrain alive). Row 0 is the north edge, NaN unknown.
py::array_t<float> heightsView(const TerrainPtr& t) {
  terrain::Grid& g = t->elevation_m;
  py::array_t<float> a({static_cast<py::ssize_t>(g.rows()), static_cast<py::ssize_t>(g.cols())},
                       {static_cast<py::ssize_t>(g.cols() * sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
                       g.data(), py::cast(t));
  a.attr("setflags")(py::arg("write") = false);  // a Terrain's heights change only through the library
  return a;
}

TerrainPtr terrainFromHeights(py::array_t<double, py::array::c_style | py::array::forcecast> heights, double resolution_m) {
  if (heights.ndim() != 2) throw terrain::TerrainError("heights must be a 2-D array (rows x cols), got " + std::to_string(heights.ndim()) + " dimensions");
  if (!(resolution_m > 0 && resolution_m <= 1000)) throw terrain::TerrainError("resolution_m must be in (0, 1000] m");
  const auto rows = heights.shape(0), cols = heights.shape(1);
  if (rows < 3 || cols < 3) throw terrain::TerrainError("heights must be at least 3 x 3 cells");
  if (rows * cols > terrain::kMaxCells) throw terrain::TerrainError("heights have more cells than travsim accepts (" + std::to_string(terrain::kMaxCells) + ")");
  auto t = std::make_shared<terrain::Heightmap>();
  t->geometry.rows = static_cast<int>(rows), t->geometry.cols = static_cast<int>(cols);
  t->geometry.resolution_m = resolution_m;
  t->geometry.geotransform = {0.0, resolution_m, 0.0, rows * resolution_m, 0.0, -resolution_m};
  t->elevation_m.resize(rows, cols);
  auto h = heights.unchecked<2>();
  for (py::ssize_t r = 0; r < rows; ++r)
    for (py::ssize_t c = 0; c < cols; ++c) {
      const double v = h(r, c);
      if (std::isinf(v)) throw terrain::TerrainError("heights[" + std::to_string(r) + ", " + std::to_string(c) + "] is infinite");
      t->elevation_m(r, c) = static_cast<float>(v);
    }
  t->metadata["TRAVSIM_SOURCE"] = "python array";
  return t;
}

TerrainPtr generate(const std::string& kind, std::array<double, 2> size_m, double resolution_m, std::uint64_t seed,
                    const py::kwargs& params) {
  terrain::GeneratorParams p;
  p.kind = terrain::parseTerrainKind(kind);
  p.size_x_m = size_m[0], p.size_y_m = size_m[1], p.resolution_m = resolution_m, p.seed = seed;
  for (const auto& [key_obj, value] : params) {
    const std::string key = py::str(key_obj);
    auto num = [&] { return value.cast<double>(); };
    if (key == "slope_deg") p.slope_deg = num();
    else if (key == "ramp_length_m") p.ramp_length_m = num();
    else if (key == "at_m") p.at_m = num();
    else if (key == "axis") p.axis = value.cast<std::string>().at(0);
    else if (key == "step_height_m") p.step_height_m = num();
    else if (key == "rise_m") p.rise_m = num();
    else if (key == "run_m") p.run_m = num();
    else if (key == "stair_count") p.stair_count = value.cast<int>();
    else if (key == "ditch_width_m") p.ditch_width_m = num();
    else if (key == "ditch_depth_m") p.ditch_depth_m = num();
    else if (key == "amplitude_m") p.amplitude_m = num();
    else if (key == "base_m") p.base_m = num();
    else if (key == "bar_width_m") p.bar_width_m = num();
    else if (key == "bar_height_m") p.bar_height_m = num();
    else if (key == "bar_spacing_m") p.bar_spacing_m = num();
    else if (key == "radius_m") p.radius_m = num();
    else if (key == "density_per_m2") p.density_per_m2 = num();
    else if (key == "wavelength_m") p.wavelength_m = num();
    else if (key == "octaves") p.octaves = value.cast<int>();
    else if (key == "rock_min_height_m") p.rock_min_height_m = num();
    else if (key == "rock_max_height_m") p.rock_max_height_m = num();
    else if (key == "rock_min_size_m") p.rock_min_size_m = num();
    else if (key == "rock_max_size_m") p.rock_max_size_m = num();
    else if (key == "rock_density_per_m2") p.rock_density_per_m2 = num();
    else throw terrain::TerrainError("generate_terrain: unknown parameter '" + key +
                                     "' (the GeneratorParams fields of terrain/generators.h: slope_deg, ramp_length_m, "
                                     "at_m, axis, step_height_m, rise_m, run_m, stair_count, ditch_width_m, ditch_depth_m, "
                                     "bar_width_m, bar_height_m, bar_spacing_m, amplitude_m, radius_m, density_per_m2, "
                                     "wavelength_m, octaves, rock_min/max_height_m, rock_min/max_size_m, "
                                     "rock_density_per_m2, base_m)");
  }
  return std::make_shared<terrain::Heightmap>(terrain::generateTerrain(p));
}

// features.csv's columns as numpy arrays (dir as a list of names).
py::dict featuresDict(const TerrainPtr& t, double tile_m, const std::optional<std::string>& robot) {
  const terrain::TileGrid grid = terrain::makeTileGrid(t->geometry, tile_m);
  const terrain::Footprint fp = robot ? sim::footprintOf(sim::loadRobot(*robot)) : terrain::Footprint{tile_m, tile_m};
  const auto features = terrain::computeAllTransitionFeatures(*t, tile_m, fp);
  const auto n = static_cast<py::ssize_t>(features.size());
  py::array_t<int> row(n), col(n), valid(n);
  py::array_t<double> x(n), y(n);
  py::list dir;
  const auto& names = terrain::featureNames();
  std::vector<py::array_t<double>> columns;
  for (size_t k = 0; k < names.size(); ++k) columns.emplace_back(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& f = features[static_cast<size_t>(i)];
    row.mutable_at(i) = f.row, col.mutable_at(i) = f.col, valid.mutable_at(i) = f.valid;
    dir.append(terrain::directionName(f.dir));
    x.mutable_at(i) = grid.centerX(f.col), y.mutable_at(i) = grid.centerY(f.row);
    const auto v = f.values();
    for (size_t k = 0; k < names.size(); ++k) columns[k].mutable_at(i) = v[k];
  }
  py::dict out;
  out["row"] = row, out["col"] = col, out["dir"] = dir;
  for (size_t k = 0; k < names.size(); ++k) out[py::str(names[k])] = columns[k];
  out["valid"] = valid, out["x_m"] = x, out["y_m"] = y;
  return out;
}

py::dict trialDict(const std::string& robot, const TerrainPtr& t, std::array<int, 2> tile, const std::string& dir,
                   double tile_m, std::uint64_t seed, double approach_m, std::optional<double> approach_turn_deg) {
  nlohmann::json report;
  {
    py::gil_scoped_release release;
    const sim::World world = sim::buildWorld(*t, sim::loadRobot(robot));
    const terrain::TileGrid grid = terrain::makeTileGrid(t->geometry, tile_m);
    sim::TrialSpec spec;
    spec.row = tile[0], spec.col = tile[1], spec.dir = terrain::parseDirection(dir), spec.seed = seed;
    if (!(approach_m >= 0 && approach_m <= tile_m)) throw app::TrialInputError("approach_m must be in [0, tile_m]");
    spec.approach_m = approach_m;
    spec.approach_turn_rad = approach_turn_deg ? degToRad(*approach_turn_deg) : sim::approachTurnFromSeed(seed);
    report = app::runTrialReport(world, grid, spec);
  }
  return jsonToPython(report);
}

// SIGINT during a campaign stops its workers after their current trial (everything finished is
// committed, so --resume or resume=True completes it); KeyboardInterrupt is raised afterwards.
std::atomic<bool> g_campaign_cancel{false};
extern "C" void onSigint(int) { g_campaign_cancel = true; }

py::dict campaign(const std::string& robot, const std::string& terrain_path, const std::string& out,
                  std::optional<std::int64_t> trials, std::uint64_t seed, int threads, double tile_m, double approach_m,
                  bool resume, const std::optional<py::function>& progress) {
  label::CampaignConfig c;
  c.robot = robot, c.terrain_path = terrain_path, c.seed = seed, c.threads = threads, c.tile_m = tile_m,
  c.approach_m = approach_m;
  if (trials) c.selection = label::CampaignConfig::Selection::Count, c.trials = *trials;
  else c.selection = label::CampaignConfig::Selection::All;
  g_campaign_cancel = false;
  struct sigaction ours {}, previous {};
  ours.sa_handler = onSigint;
  sigemptyset(&ours.sa_mask);
  sigaction(SIGINT, &ours, &previous);
  std::optional<py::error_already_set> callback_error;
  label::CampaignSummary summary;
  try {
    py::gil_scoped_release release;
    summary = label::runCampaign(
        c, out, resume,
        [&](const label::CampaignProgress& p) {
          if (!progress || callback_error) return;
          py::gil_scoped_acquire acquire;
          try {
            py::dict d;
            d["done"] = p.done, d["total"] = p.total, d["resumed"] = p.resumed;
            d["trials_per_s"] = p.trials_per_s, d["eta_s"] = p.eta_s, d["elapsed_s"] = p.elapsed_s;
            py::dict outcomes;
            for (const auto& [o, n] : p.outcomes) outcomes[sim::outcomeName(o)] = n;
            d["outcomes"] = outcomes;
            (*progress)(d);
          } catch (py::error_already_set& e) {
            callback_error = std::move(e);
            g_campaign_cancel = true;
          }
        },
        &g_campaign_cancel);
  } catch (...) {
    sigaction(SIGINT, &previous, nullptr);
    throw;
  }
  sigaction(SIGINT, &previous, nullptr);
  if (callback_error) throw std::move(*callback_error);
  if (g_campaign_cancel) {
    PyErr_SetString(PyExc_KeyboardInterrupt, ("campaign interrupted after " + std::to_string(summary.progress.done) + " of " +
                                              std::to_string(summary.progress.total) +
                                              " trials; everything finished is in " + out + " (resume=True completes it)")
                                                 .c_str());
    throw py::error_already_set();
  }
  py::dict d;
  d["dir"] = summary.dir, d["planned"] = summary.planned, d["candidates"] = summary.candidates;
  d["done"] = summary.progress.done, d["sim_s"] = summary.sim_s, d["wall_s"] = summary.wall_s;
  py::dict outcomes;
  for (const auto& [o, n] : summary.progress.outcomes) outcomes[sim::outcomeName(o)] = n;
  d["outcomes"] = outcomes;
  return d;
}

ModelPtr train(const std::string& campaign_dir, const std::string& kind, int hidden, int max_depth, int repeats,
               double test_fraction, std::uint64_t seed, int threads) {
  py::gil_scoped_release release;
  label::TrainParams p;
  p.kind = label::parseModelKind(kind);
  p.hidden = hidden, p.max_depth = max_depth, p.seed = seed, p.threads = threads;
  const label::Dataset data = label::loadDataset(campaign_dir);
  const label::Evaluation eval = label::evaluateBySplits(data, p, repeats, test_fraction);
  return std::make_shared<label::Model>(label::trainModel(data, p, eval));
}

// One row per transition: a dict of feature columns (as features() returns) or a 2-D array whose
// columns are model_inputs order. Returns P(success) per row.
py::array_t<double> predict(const label::Model& m, const py::object& x) {
  std::vector<std::vector<double>> rows;
  if (py::isinstance<py::dict>(x)) {
    const py::dict d = x.cast<py::dict>();
    if (!d.contains("dir")) throw label::ModelError("predict: the features need a 'dir' column (as features() returns)");
    const py::list dirs = d["dir"].cast<py::list>();
    std::vector<py::array_t<double, py::array::forcecast>> cols;
    for (const std::string& name : terrain::featureNames()) {
      if (!d.contains(name.c_str())) throw label::ModelError("predict: the features lack the column '" + name + "'");
      cols.push_back(d[name.c_str()].cast<py::array_t<double, py::array::forcecast>>());
      if (cols.back().size() != static_cast<py::ssize_t>(dirs.size()))
        throw label::ModelError("predict: column '" + name + "' has another length than 'dir'");
    }
    // A model of approach trials also takes the entry turn (45 deg steps); absent: straight on.
    std::optional<py::array_t<double, py::array::forcecast>> entry;
    if (m.knowsEntryTurns() && d.contains(label::kEntryTurnFeature)) {
      entry = d[label::kEntryTurnFeature].cast<py::array_t<double, py::array::forcecast>>();
      if (entry->size() != static_cast<py::ssize_t>(dirs.size()))
        throw label::ModelError(std::string("predict: column '") + label::kEntryTurnFeature + "' has another length than 'dir'");
    }
    for (size_t i = 0; i < dirs.size(); ++i) {
      std::vector<double> f;
      for (const auto& c : cols) f.push_back(c.at(static_cast<py::ssize_t>(i)));
      std::optional<int> steps;
      if (m.knowsEntryTurns()) steps = entry ? static_cast<int>(std::lround(entry->at(static_cast<py::ssize_t>(i)))) : 0;
      rows.push_back(label::modelInputs(f, terrain::parseDirection(dirs[i].cast<std::string>()), steps));
    }
  } else {
    const auto a = x.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    if (a.ndim() != 2 || a.shape(1) != static_cast<py::ssize_t>(m.feature_names.size()))
      throw label::ModelError("predict: expected a 2-D array with " + std::to_string(m.feature_names.size()) +
                              " columns (model_inputs order)");
    for (py::ssize_t i = 0; i < a.shape(0); ++i) rows.emplace_back(a.data(i, 0), a.data(i, 0) + a.shape(1));
  }
  std::vector<double> p;
  {
    py::gil_scoped_release release;
    p = m.predict(rows);
  }
  return py::array_t<double>(static_cast<py::ssize_t>(p.size()), p.data());
}

py::array_t<float> mapsArray(const label::TraversabilityMaps& maps) {
  const auto rows = static_cast<py::ssize_t>(maps.geometry.rows), cols = static_cast<py::ssize_t>(maps.geometry.cols);
  py::array_t<float> out({static_cast<py::ssize_t>(terrain::kDirectionCount), rows, cols});
  auto o = out.mutable_unchecked<3>();
  for (int k = 0; k < terrain::kDirectionCount; ++k)
    for (py::ssize_t r = 0; r < rows; ++r)
      for (py::ssize_t c = 0; c < cols; ++c) o(k, r, c) = maps.p[static_cast<size_t>(k)](r, c);
  return out;
}

label::TraversabilityMaps mapsFromArray(py::array_t<float, py::array::c_style | py::array::forcecast> a, double tile_m,
                                        double terrain_height_m, const std::string& robot) {
  if (a.ndim() != 3 || a.shape(0) != terrain::kDirectionCount)
    throw label::MapsError("maps must be an array of 8 x rows x cols (bands N, NE, E, SE, S, SW, W, NW)");
  label::TraversabilityMaps m;
  m.robot = robot, m.tile_m = tile_m, m.terrain_height_m = terrain_height_m;
  m.geometry.rows = static_cast<int>(a.shape(1)), m.geometry.cols = static_cast<int>(a.shape(2));
  m.geometry.resolution_m = tile_m;
  m.geometry.geotransform = {0.0, tile_m, 0.0, terrain_height_m, 0.0, -tile_m};
  auto v = a.unchecked<3>();
  for (int k = 0; k < terrain::kDirectionCount; ++k) {
    m.p[static_cast<size_t>(k)].resize(a.shape(1), a.shape(2));
    for (py::ssize_t r = 0; r < a.shape(1); ++r)
      for (py::ssize_t c = 0; c < a.shape(2); ++c) m.p[static_cast<size_t>(k)](r, c) = v(k, r, c);
  }
  label::checkMaps(m, "maps");
  return m;
}

py::dict settleDict(const std::string& robot, const std::string& terrain_path, const std::string& out, double stride_m,
                    int headings, const std::string& method, int threads, double max_time_s) {
  label::PoseMapConfig c;
  c.robot = robot, c.terrain_path = terrain_path, c.stride_m = stride_m, c.headings = headings, c.threads = threads;
  c.max_time_s = max_time_s;
  if (method == "physics") c.method = label::PoseMethod::Physics;
  else if (method == "quasi-static") c.method = label::PoseMethod::QuasiStatic;
  else throw label::PoseMapError("settle: method must be 'physics' or 'quasi-static', got '" + method + "'");
  std::vector<label::PoseSample> samples;
  {
    py::gil_scoped_release release;
    label::runPoseMap(c, out, "");
    samples = label::loadPoseCsv(std::filesystem::path(out).replace_extension(".csv").string());
  }
  const auto n = static_cast<py::ssize_t>(samples.size());
  py::array_t<int> row(n), col(n), contacts(n), stable(n);
  py::array_t<double> x(n), y(n), heading(n), roll(n), pitch(n), height(n), spread(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const label::PoseSample& s = samples[static_cast<size_t>(i)];
    row.mutable_at(i) = s.row, col.mutable_at(i) = s.col, x.mutable_at(i) = s.x_m, y.mutable_at(i) = s.y_m;
    heading.mutable_at(i) = s.heading_deg, roll.mutable_at(i) = s.pose.roll_rad, pitch.mutable_at(i) = s.pose.pitch_rad;
    height.mutable_at(i) = s.pose.height_m, contacts.mutable_at(i) = s.pose.contacts, spread.mutable_at(i) = s.pose.spread_m;
    stable.mutable_at(i) = s.pose.stable;
  }
  py::dict d;
  d["row"] = row, d["col"] = col, d["x_m"] = x, d["y_m"] = y, d["heading_deg"] = heading, d["roll_rad"] = roll;
  d["pitch_rad"] = pitch, d["height_m"] = height, d["contacts"] = contacts, d["spread_m"] = spread, d["stable"] = stable;
  return d;
}

std::int64_t trialPatches(const terrain::Heightmap& t, const std::string& campaign_dir, const std::string& out,
                          std::array<double, 2> size_m, double resolution_m) {
  label::PatchConfig c;
  c.size_x_m = size_m[0], c.size_y_m = size_m[1], c.resolution_m = resolution_m;
  if (!(c.size_x_m > 0 && c.size_y_m > 0 && c.resolution_m > 0) || c.size_x_m / c.resolution_m > 4096 ||
      c.size_y_m / c.resolution_m > 4096)
    throw label::PoseMapError("patches: size_m / resolution_m must be positive and at most 4096 samples a side");
  py::gil_scoped_release release;
  const std::string path = (std::filesystem::path(campaign_dir) / "trials.sqlite").string();
  if (!std::filesystem::exists(path)) throw label::CampaignError("patches: " + path + " does not exist");
  const label::TrialStore store = label::TrialStore::open(path);
  const auto identity = nlohmann::json::parse(store.meta("identity").value_or("{}"), nullptr, false);
  const double tile_m = identity.is_object() ? identity.value("tile_m", 0.65) : 0.65;
  return label::writeTrialPatches(t, store.all(), tile_m, c, out);
}

}  // namespace

PYBIND11_MODULE(_travsim, mod) {
  mod.doc() = "travsim: robot traversal simulation (MuJoCo), traversability labels, maps and paths";
  // Bad input is a ValueError with the library's message; a path that does not exist is NoPathError
  // (defined in Python, set below); anything else a RuntimeError. Nothing aborts the interpreter.
  static py::exception<InputError> input_error(mod, "InputError", PyExc_ValueError);
  static py::exception<sim::SimError> sim_error(mod, "SimulationError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(e.what());
    } catch (const sim::SimError& e) {
      sim_error(e.what());
    }
  });

  py::class_<terrain::Heightmap, TerrainPtr>(mod, "Terrain", "A heightmap: heights in m (row 0 north), its grid and CRS")
      .def_property_readonly("heights", &heightsView, "float32 rows x cols, a view of the terrain's own memory; NaN unknown")
      .def_property_readonly("resolution_m", [](const terrain::Heightmap& t) { return t.geometry.resolution_m; })
      .def_property_readonly("rows", [](const terrain::Heightmap& t) { return t.geometry.rows; })
      .def_property_readonly("cols", [](const terrain::Heightmap& t) { return t.geometry.cols; })
      .def_property_readonly("width_m", [](const terrain::Heightmap& t) { return t.geometry.widthM(); })
      .def_property_readonly("height_m", [](const terrain::Heightmap& t) { return t.geometry.heightM(); })
      .def_property_readonly("crs_wkt", [](const terrain::Heightmap& t) { return t.geometry.crs_wkt; })
      .def_property_readonly("crs", [](const terrain::Heightmap& t) { return terrain::crsName(t.geometry.crs_wkt); },
                             "The CRS's name (\"local\" for generated terrains); crs_wkt has its WKT")
      .def_property_readonly("geotransform", [](const terrain::Heightmap& t) { return t.geometry.geotransform; })
      .def_property_readonly("metadata", [](const terrain::Heightmap& t) { return t.metadata; })
      .def("__repr__", [](const terrain::Heightmap& t) {
        return "<travsim.Terrain " + std::to_string(t.geometry.rows) + " x " + std::to_string(t.geometry.cols) + " at " +
               std::to_string(t.geometry.resolution_m) + " m>";
      });

  mod.def(
      "load_terrain",
      [](const std::string& path, std::optional<double> nodata, std::optional<double> height_scale, double height_offset_m,
         std::optional<double> input_resolution_m, int band) {
        terrain::RasterLoadOptions o;
        o.nodata = nodata, o.height_scale_m = height_scale, o.height_offset_m = height_offset_m;
        o.resolution_m = input_resolution_m, o.band = band;
        py::gil_scoped_release release;
        return std::make_shared<terrain::Heightmap>(terrain::loadRaster(path, o));
      },
      py::arg("path"), py::kw_only(), py::arg("nodata") = py::none(), py::arg("height_scale") = py::none(),
      py::arg("height_offset_m") = 0.0, py::arg("input_resolution_m") = py::none(), py::arg("band") = 1,
      "A raster (GeoTIFF, ASCII grid, PNG, ...) as a Terrain, as `travsim terrain` reads it");
  mod.def("generate_terrain", &generate, py::arg("kind"), py::arg("size_m") = std::array<double, 2>{10, 10},
          py::arg("resolution_m") = 0.05, py::arg("seed") = 0,
          "A seeded procedural terrain (kinds as `travsim terrain generate --kind`)");
  mod.def("terrain_from_heights", &terrainFromHeights, py::arg("heights"), py::arg("resolution_m"),
          "A Terrain from a rows x cols array (row 0 north, NaN unknown) in a local metric frame");
  mod.def(
      "save_terrain", [](const terrain::Heightmap& t, const std::string& path) { terrain::writeHeightmap(path, t); },
      py::arg("terrain"), py::arg("path"), "Writes a Float32 GeoTIFF (metadata kept)");
  mod.def("features", &featuresDict, py::arg("terrain"), py::arg("tile_m") = 0.65, py::arg("robot") = py::none(),
          "features.csv's columns as numpy arrays: every tile x 8 directions (robot: its footprint)");
  mod.def(
      "geometric_labels",
      [](const terrain::Heightmap& t, double traversable_rad, double untraversable_rad) {
        terrain::GeometricLabelParams p;
        p.traversable_rad = traversable_rad, p.untraversable_rad = untraversable_rad;
        const terrain::GeometricLabels l = terrain::geometricLabels(t, p);
        const terrain::Grid& g = l.label;
        return py::array_t<float>({g.rows(), g.cols()}, g.data());
      },
      py::arg("terrain"), py::kw_only(), py::arg("traversable_slope_rad") = 0.5, py::arg("untraversable_slope_rad") = 0.8,
      "1 traversable, 0 not, NaN unknown, per cell (as `travsim terrain labels`)");

  mod.def("robots", &sim::listRobots, "Names of the built-in robots");
  mod.def(
      "robot", [](const std::string& name) {
        const sim::RobotSpec r = sim::loadRobot(name);
        py::dict d;
        d["name"] = r.name, d["description"] = r.description, d["locomotion"] = sim::locomotionName(r.locomotion);
        d["mass_kg"] = r.mass_kg, d["nominal_speed_mps"] = r.nominal_speed_mps, d["max_yaw_rate_radps"] = r.max_yaw_rate_radps;
        d["footprint_m"] = r.footprint_m, d["model_dir"] = r.model_dir, d["model_hash"] = r.sidecar_hash;
        return d;
      },
      py::arg("name"), "A robot's key numbers (as `travsim robots --json`)");
  mod.def("settle", &settleDict, py::arg("robot"), py::arg("terrain"), py::arg("out"), py::kw_only(),
          py::arg("stride_m") = 0.0, py::arg("headings") = 1, py::arg("method") = "physics", py::arg("threads") = 1,
          py::arg("max_time_s") = 2.0,
          "Resting poses on every sampled cell (as `travsim settle`, writing out and its .csv): a dict of numpy columns");
  mod.def(
      "envelope",
      [](const std::string& robot) {
        sim::Envelope e;
        {
          py::gil_scoped_release release;
          e = sim::runEnvelope(sim::loadRobot(robot));
        }
        py::dict d;
        d["robot"] = e.robot, d["ramp_up_deg"] = e.ramp_up_deg, d["step_m"] = e.step_m, d["ditch_m"] = e.ditch_m;
        d["flat_speed_mps"] = e.flat_speed_mps, d["turn_rate_radps"] = e.turn_rate_radps, d["sim_s"] = e.sim_s;
        return d;
      },
      py::arg("robot"), "The capability envelope (as `travsim envelope`): largest ramp, step, ditch; speed; turn rate");
  mod.def("patches", &trialPatches, py::arg("terrain"), py::arg("campaign"), py::arg("out"), py::kw_only(),
          py::arg("size_m") = std::array<double, 2>{2, 2}, py::arg("resolution_m") = 0.05,
          "Robot-centred height patches of a campaign's trials into out/ (as `travsim patches --campaign`); "
          "load them with travsim.load_patches(out)");
  mod.def("trial", &trialDict, py::arg("robot"), py::arg("terrain"), py::arg("tile"), py::arg("dir"), py::kw_only(),
          py::arg("tile_m") = 0.65, py::arg("seed") = 0, py::arg("approach_m") = 0.0, py::arg("approach_turn_deg") = py::none(),
          "One trial from tile (row, col) toward dir; the dict `travsim trial --json` prints");
  mod.def("campaign", &campaign, py::arg("robot"), py::arg("terrain"), py::arg("out"), py::kw_only(),
          py::arg("trials") = py::none(), py::arg("seed") = 0, py::arg("threads") = 1, py::arg("tile_m") = 0.65,
          py::arg("approach_m") = 0.0, py::arg("resume") = false, py::arg("progress") = py::none(),
          "A campaign into the directory `out` (as `travsim campaign`; trials=None: every transition). "
          "progress(dict) is called as results are committed; Ctrl-C stops it cleanly (KeyboardInterrupt) "
          "with every finished trial kept; resume=True completes it.");

  py::class_<label::Model, ModelPtr>(mod, "Model", "A trained traversability model (MLP, tree or forest)")
      .def_property_readonly("robot", [](const label::Model& m) { return m.robot; })
      .def_property_readonly("kind", [](const label::Model& m) { return std::string(label::modelKindName(m.kind)); })
      .def_property_readonly("model_inputs", [](const label::Model& m) { return m.feature_names; })
      .def_property_readonly("evaluation", [](const label::Model& m) {
        py::dict d;
        for (const auto& [name, metric] : {std::pair{"accuracy", m.evaluation.accuracy}, {"sensitivity", m.evaluation.sensitivity},
                                           {"specificity", m.evaluation.specificity}, {"roc_auc", m.evaluation.auc}})
          d[name] = py::make_tuple(metric.mean, metric.std);
        return d;
      })
      .def("predict", &predict, py::arg("features"),
           "P(success) per transition: a dict as features() returns (a model of approach trials also reads an "
           "entry_turn_steps column, -1/0/+1 x 45 deg; absent: straight on), or a 2-D array in model_inputs order")
      .def("save", [](const label::Model& m, const std::string& path) { label::saveModel(m, path); }, py::arg("path"));
  mod.def("train", &train, py::arg("campaign"), py::kw_only(), py::arg("kind") = "mlp", py::arg("hidden") = 10,
          py::arg("max_depth") = 8, py::arg("repeats") = 100, py::arg("test_fraction") = 0.2, py::arg("seed") = 0,
          py::arg("threads") = 1,
          "Trains on a campaign directory (as `travsim train`), evaluated over `repeats` random splits");
  mod.def(
      "load_model", [](const std::string& path) { return std::make_shared<label::Model>(label::loadModel(path)); },
      py::arg("path"));
  mod.def(
      "maps",
      [](const label::Model& m, const terrain::Heightmap& t, double tile_m) {
        label::TraversabilityMaps maps;
        {
          py::gil_scoped_release release;
          maps = label::computeMaps(m, t, tile_m);
        }
        return mapsArray(maps);
      },
      py::arg("model"), py::arg("terrain"), py::arg("tile_m") = 0.65,
      "P(success) of every tile x 8 directions: float32 8 x rows x cols, bands N, NE, E, SE, S, SW, W, NW (NaN unknown)");
  mod.def(
      "load_maps", [](const std::string& path) { return mapsArray(label::loadMapsGeoTiff(path)); }, py::arg("path"),
      "A maps.tif (as `travsim map` writes it) as 8 x rows x cols");
  mod.def(
      "plan",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> maps, std::array<double, 2> start_m,
         std::array<double, 2> goal_m, double tile_m, double terrain_height_m, double lambda_, double min_p,
         double min_path_p, const std::string& planner) {
        const label::TraversabilityMaps m = mapsFromArray(maps, tile_m, terrain_height_m, "");
        plan::RouteRequest req;
        req.from = {start_m[0], start_m[1]}, req.to = {goal_m[0], goal_m[1]};
        req.planner = plan::parsePlanner(planner);
        req.cost.lambda = lambda_, req.cost.min_probability = min_p, req.min_path_probability = min_path_p;
        const plan::Route r = plan::planRoute(m, req);
        py::dict d;
        d["found"] = r.found, d["why_not"] = r.why_not;
        py::list tiles, points;
        for (const auto& t : r.tiles) tiles.append(py::make_tuple(t.row, t.col));
        for (const auto& p : r.points) points.append(py::make_tuple(p.x, p.y));
        d["tiles"] = tiles, d["points_m"] = points, d["edge_p"] = r.edge_p;
        // Found or refused (then the safest path's): how each transition was weighed.
        py::list transitions;
        for (const auto& t : r.transitions)
          transitions.append(py::dict(py::arg("step") = t.step, py::arg("row") = t.from.row, py::arg("col") = t.from.col,
                                      py::arg("dir") = terrain::directionName(t.dir),
                                      py::arg("entry_turn_deg") = t.entry_turn_deg, py::arg("p") = t.p));
        d["transitions"] = transitions;
        d["success_probability"] = r.success_probability, d["best_success_probability"] = r.best_success_probability;
        d["length_m"] = r.length_m, d["cost"] = r.cost, d["lambda_used"] = r.lambda_used;
        return d;
      },
      py::arg("maps"), py::arg("start_m"), py::arg("goal_m"), py::kw_only(), py::arg("tile_m") = 0.65,
      py::arg("terrain_height_m"), py::arg("lambda_") = 10.0, py::arg("min_p") = 0.5, py::arg("min_path_p") = 0.0,
      py::arg("planner") = "dijkstra",
      "A path over the maps (terrain local frame, m); found=False with why_not when there is none");
  mod.def(
      "replay",
      [](const std::string& robot, const terrain::Heightmap& t, const std::vector<std::array<double, 2>>& points_m, double tile_m) {
        std::vector<plan::Waypoint> pts;
        for (const auto& p : points_m) pts.push_back({p[0], p[1]});
        plan::ReplayResult r;
        {
          py::gil_scoped_release release;
          plan::ReplayOptions o;
          o.tile_m = tile_m;
          r = plan::replayRoute(robot, t, pts, o);
        }
        py::dict d;
        d["reached"] = r.reached, d["outcome"] = sim::outcomeName(r.outcome), d["detail"] = r.detail;
        d["failed_leg"] = r.failed_leg, d["legs"] = r.legs, d["time_s"] = r.time_s, d["distance_m"] = r.distance_m;
        return d;
      },
      py::arg("robot"), py::arg("terrain"), py::arg("points_m"), py::kw_only(), py::arg("tile_m") = 0.65,
      "Drives the path in MuJoCo (as `travsim replay`)");
  mod.def(
      "render_scene",
      [](const std::string& robot, const terrain::Heightmap& t, std::array<double, 3> pose, int width, int height,
         const std::string& camera, double tile_m) {
        sim::Image img;
        {
          py::gil_scoped_release release;
          const sim::World world = sim::buildWorld(t, sim::loadRobot(robot));
          sim::DataPtr d = sim::makeData(world);
          sim::placeRobotOnGround(world, d.get(), pose[0], pose[1], pose[2]);
          sim::Renderer renderer(world, width, height, sim::Quality::Figure, tile_m);
          sim::CameraSpec cam;
          cam.kind = sim::parseCameraKind(camera);
          img = renderer.render(d.get(), cam);
        }
        py::array_t<std::uint8_t> out({img.height, img.width, 3});
        std::memcpy(out.mutable_data(), img.rgb.data(), img.rgb.size());
        return out;
      },
      py::arg("robot"), py::arg("terrain"), py::arg("pose"), py::kw_only(), py::arg("width") = 640,
      py::arg("height") = 480, py::arg("camera") = "chase", py::arg("tile_m") = 0.65,
      "An RGB image (height x width x 3, uint8) of the robot at pose (x_m, y_m, yaw_rad)");
}
