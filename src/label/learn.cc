#include "label/learn.h"

#include "common/hash.h"
#include "common/json_number.h"
#include "common/parallel.h"
#include "common/files.h"
#include "common/units.h"
#include "label/campaign.h"
#include "sim/trial.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <malloc.h>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::label {
namespace {

constexpr float kMlpTarget = 0.95f;  // inside the (-1, 1) range of the symmetric sigmoid

struct SplitRng {
  std::uint64_t state;
  std::uint64_t next() { return mix64(state++); }
};

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

bool isDiagonal(terrain::Direction d) {
  const auto o = terrain::directionOffset(d);
  return o[0] != 0 && o[1] != 0;
}

// The approach trial's turn in 45 deg steps; nullopt for a dataset of centre starts.
std::optional<int> entryTurnOf(const Dataset& d, std::uint64_t seed) {
  if (!hasEntryTurns(d.feature_names)) return std::nullopt;
  return static_cast<int>(std::lround(sim::approachTurnFromSeed(seed) / (0.25 * kPi)));
}

void addRow(Dataset& d, const std::vector<double>& transition_features, terrain::Direction dir, std::uint64_t seed,
            sim::Outcome outcome) {
  if (outcome == sim::Outcome::SimError) {
    ++d.excluded_sim_error;
    return;
  }
  std::vector<double> row = modelInputs(transition_features, dir, entryTurnOf(d, seed));
  for (double v : row)
    if (!std::isfinite(v)) {
      ++d.excluded_invalid;
      return;
    }
  d.x.push_back(std::move(row));
  d.y.push_back(outcome == sim::Outcome::Success ? 1 : 0);
}

void checkUsable(const Dataset& d) {
  if (d.x.empty())
    throw ModelError(d.source + ": no usable trials (" + std::to_string(d.excluded_sim_error) + " sim_error, " +
                        std::to_string(d.excluded_invalid) + " with unknown features)");
  const auto pos = d.positives();
  if (pos == 0 || pos == static_cast<std::int64_t>(d.y.size()))
    throw ModelError(d.source + ": every usable trial is a " + (pos == 0 ? "failure" : "success") +
                        "; a model needs both classes");
}

// Trials of a campaign that ran approach trials carry their entry turn (from their seeds).
bool approachCampaign(const fs::path& dir) { return campaignApproachM(dir.string()) > 0; }

Dataset loadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError(path + ": cannot be read");
  Dataset d;
  d.source = path;
  d.feature_names = modelFeatureNames(approachCampaign(fs::path(path).parent_path()));
  std::string line;
  if (!std::getline(in, line)) throw ModelError(path + ": empty file (no header)");
  const auto header = splitCsvLine(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  std::vector<std::string> needed = {"robot", "footprint_length_m", "footprint_width_m", "dir", "outcome"};
  if (hasEntryTurns(d.feature_names)) needed.push_back("seed");  // the approach turn is drawn from it
  for (const std::string& f : terrain::featureNames()) needed.push_back(f);
  std::string missing;
  for (const std::string& n : needed)
    if (!col.count(n)) missing += (missing.empty() ? "" : ", ") + n;
  if (!missing.empty()) throw ModelError(path + ": missing columns: " + missing);
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const auto cells = splitCsvLine(line);
    if (cells.size() < header.size())
      throw ModelError(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                          " cells, header has " + std::to_string(header.size()));
    if (d.robot.empty()) d.robot = cells[col["robot"]];
    else if (cells[col["robot"]] != d.robot)
      throw ModelError(path + ":" + std::to_string(line_no) + ": robot '" + cells[col["robot"]] +
                          "' in a dataset of '" + d.robot + "'");
    auto number = [&](const std::string& f) {
      const std::string& cell = cells[col[f]];
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size())
        throw ModelError(path + ":" + std::to_string(line_no) + ": column '" + f + "' is not a number: '" +
                            cell + "'");
      return v;
    };
    const terrain::Footprint fp{number("footprint_length_m"), number("footprint_width_m")};
    if (!(fp.length_m > 0 && fp.width_m > 0))
      throw ModelError(path + ":" + std::to_string(line_no) + ": the robot footprint must be positive");
    if (line_no == 2) d.footprint = fp;
    else if (fp.length_m != d.footprint.length_m || fp.width_m != d.footprint.width_m)
      throw ModelError(path + ":" + std::to_string(line_no) + ": footprint differs from the first row's");
    std::vector<double> feats;
    for (const std::string& f : terrain::featureNames()) feats.push_back(number(f));
    terrain::Direction dir;
    try {
      dir = terrain::parseDirection(cells[col["dir"]]);
    } catch (const std::exception&) {
      throw ModelError(path + ":" + std::to_string(line_no) + ": column 'dir' is not a direction: '" +
                          cells[col["dir"]] + "'");
    }
    const std::string& o = cells[col["outcome"]];
    sim::Outcome outcome;
    if (o == "success") outcome = sim::Outcome::Success;
    else if (o == "stuck") outcome = sim::Outcome::Stuck;
    else if (o == "tipped") outcome = sim::Outcome::Tipped;
    else if (o == "off_map") outcome = sim::Outcome::OffMap;
    else if (o == "sim_error") outcome = sim::Outcome::SimError;
    else throw ModelError(path + ":" + std::to_string(line_no) + ": unknown outcome '" + o + "'");
    std::uint64_t seed = 0;
    if (hasEntryTurns(d.feature_names)) {
      const std::string& cell = cells[col["seed"]];
      char* end = nullptr;
      seed = std::strtoull(cell.c_str(), &end, 10);
      if (cell.empty() || end != cell.c_str() + cell.size())
        throw ModelError(path + ":" + std::to_string(line_no) + ": column 'seed' is not a trial seed: '" + cell + "'");
    }
    addRow(d, feats, dir, seed, outcome);
  }
  return d;
}

cv::Mat toMat(const std::vector<std::vector<double>>& rows, const std::vector<double>& mean,
              const std::vector<double>& scale) {
  const int n = static_cast<int>(rows.size()), f = static_cast<int>(mean.size());
  cv::Mat m(n, f, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < f; ++j) m.at<float>(i, j) = static_cast<float>((rows[i][j] - mean[j]) / scale[j]);
  return m;
}

void fitNormalisation(const std::vector<std::vector<double>>& rows, std::vector<double>* mean,
                      std::vector<double>* scale) {
  const size_t f = rows.front().size();
  mean->assign(f, 0.0);
  scale->assign(f, 0.0);
  for (const auto& r : rows)
    for (size_t j = 0; j < f; ++j) (*mean)[j] += r[j];
  for (double& m : *mean) m /= rows.size();
  for (const auto& r : rows)
    for (size_t j = 0; j < f; ++j) (*scale)[j] += (r[j] - (*mean)[j]) * (r[j] - (*mean)[j]);
  for (double& s : *scale) {
    s = std::sqrt(s / rows.size());
    if (s < 1e-12) s = 1.0;  // a constant feature carries no information; keep it finite
  }
}

cv::Ptr<cv::ml::StatModel> fit(const cv::Mat& x, const std::vector<int>& y, const TrainParams& p) {
  // OpenCV's thread pool costs more than it gains on 2,000 small samples (mostly system time), and
  // one thread keeps training reproducible and off the cores a campaign may be using. Once per
  // process: setNumThreads from two training threads at a time crashes inside TBB.
  static std::once_flag one_opencv_thread;
  std::call_once(one_opencv_thread, [] { cv::setNumThreads(1); });
  cv::theRNG().state = p.seed ? p.seed : 0x1234567ULL;  // OpenCV's weight init and bagging draw from it
  const int n = x.rows, f = x.cols;
  if (p.kind == ModelKind::Mlp) {
    cv::Mat targets(n, 1, CV_32F);
    for (int i = 0; i < n; ++i) targets.at<float>(i) = y[i] ? kMlpTarget : -kMlpTarget;
    auto mlp = cv::ml::ANN_MLP::create();
    const cv::Mat layers = (cv::Mat_<int>(3, 1) << f, p.hidden, 1);
    mlp->setLayerSizes(layers);
    mlp->setActivationFunction(cv::ml::ANN_MLP::SIGMOID_SYM, 1.0, 1.0);
    mlp->setTrainMethod(cv::ml::ANN_MLP::RPROP, 0.1);
    mlp->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, p.mlp_iterations, 1e-7));
    mlp->train(cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, targets),
               cv::ml::ANN_MLP::NO_INPUT_SCALE | cv::ml::ANN_MLP::NO_OUTPUT_SCALE);
    return mlp;
  }
  cv::Mat targets(n, 1, CV_32F);
  for (int i = 0; i < n; ++i) targets.at<float>(i) = static_cast<float>(y[i]);
  cv::Mat var_type(f + 1, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));  // regression on 0/1
  const auto data = cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, targets, cv::noArray(), cv::noArray(),
                                              cv::noArray(), var_type);
  if (p.kind == ModelKind::Tree) {
    auto tree = cv::ml::DTrees::create();
    tree->setMaxDepth(p.max_depth);
    tree->setMinSampleCount(p.min_samples);
    tree->setCVFolds(p.cv_folds);
    tree->setUseSurrogates(false);
    tree->setUse1SERule(true);
    tree->setTruncatePrunedTree(true);
    tree->setRegressionAccuracy(1e-6f);
    tree->train(data);
    return tree;
  }
  auto forest = cv::ml::RTrees::create();
  forest->setMaxDepth(p.max_depth);
  forest->setMinSampleCount(p.min_samples);
  forest->setRegressionAccuracy(1e-6f);
  forest->setActiveVarCount(0);
  forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, p.forest_trees, 0));
  forest->train(data);
  return forest;
}

std::vector<double> predictWith(const cv::Ptr<cv::ml::StatModel>& m, ModelKind kind, const cv::Mat& x) {
  cv::Mat out;
  m->predict(x, out);
  std::vector<double> p(x.rows);
  for (int i = 0; i < x.rows; ++i) {
    const double v = out.at<float>(i, 0);
    p[i] = std::clamp(kind == ModelKind::Mlp ? 0.5 * (v / kMlpTarget + 1.0) : v, 0.0, 1.0);
  }
  return p;
}

struct Scores {
  double accuracy, sensitivity, specificity, auc;
};

Scores score(const std::vector<double>& p, const std::vector<int>& y) {
  double tp = 0, tn = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const bool pred = p[i] >= 0.5;
    if (pred && y[i]) ++tp;
    else if (pred) ++fp;
    else if (y[i]) ++fn;
    else ++tn;
  }
  // ROC AUC by the rank-sum statistic, ties counted half.
  std::vector<size_t> idx(p.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  double rank_sum = 0, pos = tp + fn, neg = tn + fp;
  for (size_t i = 0; i < idx.size();) {
    size_t j = i;
    while (j < idx.size() && p[idx[j]] == p[idx[i]]) ++j;
    const double avg_rank = 0.5 * (i + 1 + j);
    for (size_t k = i; k < j; ++k)
      if (y[idx[k]]) rank_sum += avg_rank;
    i = j;
  }
  const double auc = pos > 0 && neg > 0 ? (rank_sum - pos * (pos + 1) / 2) / (pos * neg) : std::nan("");
  const double n = static_cast<double>(p.size());
  return {(tp + tn) / n, pos > 0 ? tp / pos : std::nan(""), neg > 0 ? tn / neg : std::nan(""), auc};
}

Metric summarise(const std::vector<double>& v) {
  Metric m;
  std::vector<double> ok;
  for (double x : v)
    if (std::isfinite(x)) ok.push_back(x);
  if (ok.empty()) return {std::nan(""), std::nan("")};
  for (double x : ok) m.mean += x;
  m.mean /= ok.size();
  for (double x : ok) m.std += (x - m.mean) * (x - m.mean);
  m.std = ok.size() > 1 ? std::sqrt(m.std / (ok.size() - 1)) : 0.0;
  return m;
}

std::string serialise(const cv::Ptr<cv::ml::StatModel>& m) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "model"
     << "{";
  m->write(fs);
  fs << "}";
  return fs.releaseAndGetString();
}

cv::Ptr<cv::ml::StatModel> deserialise(const std::string& text, ModelKind kind) {
  cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Ptr<cv::ml::StatModel> m;
  if (kind == ModelKind::Mlp) m = cv::ml::ANN_MLP::create();
  else if (kind == ModelKind::Tree) m = cv::ml::DTrees::create();
  else m = cv::ml::RTrees::create();
  m->read(fs["model"]);
  if (!m->isTrained()) throw ModelError("the stored OpenCV model is empty or corrupt");
  return m;
}

json metricJson(const Metric& m) { return {{"mean", m.mean}, {"std", m.std}}; }
json evaluationJson(const Evaluation& e) {
  return {{"accuracy", metricJson(e.accuracy)}, {"sensitivity", metricJson(e.sensitivity)},
          {"specificity", metricJson(e.specificity)}, {"roc_auc", metricJson(e.auc)},
          {"repeats", e.repeats}, {"test_fraction", e.test_fraction}, {"samples", e.samples}};
}
Metric metricFrom(const json& j) { return {j.at("mean").get<double>(), j.at("std").get<double>()}; }
// An integer field; json::exception (turned into "incomplete model file" by loadModel) when it is
// missing, not whole or out of range.
std::string opencvChecksum(const std::string& text) {
  std::ostringstream hex;
  hex << std::hex << fnv1a(text);
  return hex.str();
}

template <typename T>
T wholeAt(const json& j, const char* key) {
  if (const auto v = integerOf<T>(j.at(key))) return *v;
  throw json::other_error::create(501, std::string("field '") + key + "' must be a whole number in range, got " + j.at(key).dump(), &j);
}

Evaluation evaluationFrom(const json& j) {
  Evaluation e;
  e.accuracy = metricFrom(j.at("accuracy"));
  e.sensitivity = metricFrom(j.at("sensitivity"));
  e.specificity = metricFrom(j.at("specificity"));
  e.auc = metricFrom(j.at("roc_auc"));
  e.repeats = wholeAt<int>(j, "repeats");
  e.test_fraction = j.at("test_fraction").get<double>();
  e.samples = wholeAt<std::int64_t>(j, "samples");
  return e;
}

}  // namespace

std::int64_t Dataset::positives() const { return std::count(y.begin(), y.end(), 1); }

const std::vector<std::string>& modelFeatureNames(bool entry_turns) {
  static const std::vector<std::string> names{"height_diff_m",   "slope_rad",      "roughness_m",     "max_height_m",
                                              "corridor_step_m", "corridor_rise_m", "corridor_dip_m", "cross_slope_rad",
                                              "start_tilt_rad",  "target_tilt_rad",
                                              "footprint_start_pitch_rad",  "footprint_start_roll_rad",
                                              "footprint_start_rise_m",     "footprint_target_pitch_rad",
                                              "footprint_target_roll_rad",  "footprint_target_rise_m",
                                              "footprint_path_pitch_rad",   "footprint_path_roll_rad",
                                              "footprint_path_rise_m",      "diagonal"};
  static const std::vector<std::string> with_entry = [] {
    auto n = names;
    n.insert(n.end(), {"entry_pitch_rad", "entry_roll_rad", "entry_rise_m", kEntryTurnFeature});
    return n;
  }();
  return entry_turns ? with_entry : names;
}

std::vector<double> modelInputs(const std::vector<double>& f, terrain::Direction dir, std::optional<int> entry_turn_steps) {
  // terrain::featureNames(): height_diff_m, slope_rad, roughness_m, max_height_m, max_step_m, nan_fraction,
  // corridor_step_m, corridor_rise_m, corridor_dip_m, cross_slope_rad, start_tilt_rad, target_tilt_rad,
  // then the nine footprint features, then three per entry turn. max_step_m stays out: the largest cell-to-cell jump anywhere in A
  // and B (a rock's flank off the robot's way counts) made the asguard MLP 0.4-0.9 points less accurate
  // than corridor_step_m alone.
  if (f.size() != terrain::featureNames().size())
    throw ModelError(std::to_string(f.size()) + " transition features, expected " + std::to_string(terrain::featureNames().size()) +
                     " (terrain::featureNames())");
  std::vector<double> in{f[0], f[1], f[2], f[3], f[6], f[7], f[8], f[9], f[10], f[11]};
  in.insert(in.end(), f.begin() + 12, f.begin() + 21);
  in.push_back(isDiagonal(dir) ? 1.0 : 0.0);
  if (entry_turn_steps) {
    const int steps = *entry_turn_steps, index = terrain::entryTurnIndex(steps);
    if (index < 0) throw ModelError("an entry turn of " + std::to_string(steps) + " x 45 deg: trials measure -1, 0 and +1 only");
    const auto set = f.begin() + 21 + 3 * index;
    in.insert(in.end(), set, set + 3);
    in.push_back(steps);
  }
  return in;
}

bool hasEntryTurns(const std::vector<std::string>& names) { return !names.empty() && names.back() == kEntryTurnFeature; }

Dataset loadDatasetFiles(const std::string& dir_or_csv);

namespace {
// The campaign's terrain cell size from the manifest.json next to its store or CSV (0 when absent).
double manifestResolution(const fs::path& dir) {
  std::ifstream in(dir / "manifest.json");
  if (!in) return 0;
  const json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("terrain") || !j["terrain"].is_object()) return 0;
  const json& r = j["terrain"].value("resolution_m", json(0.0));
  return r.is_number() ? r.get<double>() : 0;
}
}  // namespace

Dataset loadDatasetPart(const std::string& dir_or_csv) {
  Dataset d = loadDatasetFiles(dir_or_csv);
  d.terrain_resolution_m = manifestResolution(fs::is_directory(dir_or_csv) ? fs::path(dir_or_csv) : fs::path(dir_or_csv).parent_path());
  return d;
}

Dataset loadDataset(const std::string& dir_or_csv) {
  Dataset d = loadDatasetPart(dir_or_csv);
  checkUsable(d);
  return d;
}

std::optional<std::string> resolutionMismatch(const Model& model, const terrain::Heightmap& terrain) {
  const double trained = model.terrain_resolution_m, now = terrain.geometry.resolution_m;
  if (!(trained > 0) || std::abs(now - trained) <= 0.01 * trained) return std::nullopt;
  std::ostringstream m;
  m << "the model was trained on a terrain of " << trained << " m cells, this one has " << now
    << " m cells: features such as roughness and step height depend on the cell size, so its predictions "
       "may not carry over (resample with terrain convert --resolution-m "
    << trained << ", or train on this resolution)";
  return m.str();
}

Dataset loadDatasetFiles(const std::string& dir_or_csv) {
  std::error_code ec;
  if (!fs::exists(dir_or_csv, ec)) throw ModelError(dir_or_csv + ": no such file or directory");
  if (fs::is_directory(dir_or_csv)) {
    const fs::path store = fs::path(dir_or_csv) / "trials.sqlite";
    if (!fs::exists(store)) {
      const fs::path csv = fs::path(dir_or_csv) / "trials.csv";
      if (fs::exists(csv)) return loadCsv(csv.string());
      throw ModelError(dir_or_csv + ": no campaign here (neither trials.sqlite nor trials.csv)");
    }
    const TrialStore s = TrialStore::open(store.string());
    Dataset d;
    d.source = store.string();
    d.robot = s.meta("robot").value_or("unknown");
    d.footprint = s.footprint();
    d.feature_names = modelFeatureNames(approachCampaign(dir_or_csv));
    for (const TrialRecord& r : s.all()) {
      if (r.features.size() != terrain::featureNames().size())
        throw ModelError(d.source + ": trial " + std::to_string(r.id) + " has " + std::to_string(r.features.size()) +
                            " features, expected " + std::to_string(terrain::featureNames().size()) +
                            " (a campaign from another travsim version: run it again)");
      addRow(d, r.features, r.dir, r.seed, r.outcome);
    }
    return d;
  }
  return loadCsv(dir_or_csv);
}

Dataset mergeDatasets(const std::vector<Dataset>& parts) {
  if (parts.empty()) throw ModelError("no datasets to merge");
  Dataset out = parts.front();
  out.source.clear();
  for (size_t i = 0; i < parts.size(); ++i) {
    const Dataset& d = parts[i];
    if (d.robot != out.robot || d.feature_names != out.feature_names ||
        std::abs(d.footprint.length_m - out.footprint.length_m) > 1e-6 || std::abs(d.footprint.width_m - out.footprint.width_m) > 1e-6)
      throw ModelError(d.source + ": another robot, footprint or feature set than " + parts.front().source);
    out.source += (i ? "+" : "") + d.source;
    if (i == 0) continue;
    out.x.insert(out.x.end(), d.x.begin(), d.x.end());
    out.y.insert(out.y.end(), d.y.begin(), d.y.end());
    out.excluded_sim_error += d.excluded_sim_error;
    out.excluded_invalid += d.excluded_invalid;
  }
  return out;
}

ModelKind parseModelKind(const std::string& name) {
  if (name == "mlp") return ModelKind::Mlp;
  if (name == "tree") return ModelKind::Tree;
  if (name == "forest") return ModelKind::Forest;
  throw ModelError("unknown model kind '" + name + "' (valid: mlp, tree, forest)");
}

const char* modelKindName(ModelKind k) {
  switch (k) {
    case ModelKind::Mlp: return "mlp";
    case ModelKind::Tree: return "tree";
    case ModelKind::Forest: return "forest";
  }
  return "?";
}

void validateTrainParams(const TrainParams& p) {
  // OpenCV's MLP refuses a hidden layer of one neuron with a raw error deep in training.
  if (p.kind == ModelKind::Mlp && !(p.hidden >= 2 && p.hidden <= 10000))
    throw ModelError("--hidden must be in [2, 10000] neurons, got " + std::to_string(p.hidden));
  if (p.kind != ModelKind::Mlp && !(p.max_depth >= 1 && p.max_depth <= 64))
    throw ModelError("--max-depth must be in [1, 64], got " + std::to_string(p.max_depth));
  if (p.min_samples < 1) throw ModelError("min_samples must be at least 1, got " + std::to_string(p.min_samples));
  if (p.mlp_iterations < 1) throw ModelError("MLP iterations must be at least 1");
  if (p.forest_trees < 1) throw ModelError("a forest needs at least one tree");
  if (p.calibration_folds != 0 && !(p.calibration_folds >= 2 && p.calibration_folds <= 100))
    throw ModelError("--calibration-folds must be 0 or in [2, 100], got " + std::to_string(p.calibration_folds));
}

Evaluation evaluateBySplits(const Dataset& data, const TrainParams& params, int repeats, double test_fraction) {
  validateTrainParams(params);
  if (repeats < 1) throw ModelError("--repeats must be at least 1");
  if (!(test_fraction > 0 && test_fraction < 1)) throw ModelError("--test-fraction must be in (0, 1)");
  const size_t n = data.x.size();
  const size_t n_test = std::max<size_t>(1, static_cast<size_t>(std::llround(test_fraction * n)));
  if (n_test >= n) throw ModelError("too few samples (" + std::to_string(n) + ") to hold out a test split");
  // Splits are independent (each seeds its own shuffle and OpenCV's thread-local RNG), so they train in
  // parallel and land in their own slots: the same numbers with any thread count.
  std::vector<double> acc(repeats), sens(repeats), spec(repeats), auc(repeats);
  auto one = [&](int rep) {
    SplitRng rng{mix64(params.seed) ^ (0x5eedULL * (rep + 1))};
    std::vector<size_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    for (size_t i = n; i > 1; --i) std::swap(idx[i - 1], idx[rng.next() % i]);
    std::vector<std::vector<double>> train_x, test_x;
    std::vector<int> train_y, test_y;
    for (size_t i = 0; i < n; ++i) {
      auto& xs = i < n_test ? test_x : train_x;
      auto& ys = i < n_test ? test_y : train_y;
      xs.push_back(data.x[idx[i]]);
      ys.push_back(data.y[idx[i]]);
    }
    if (params.balance) {  // oversample the minority class of the training split
      std::vector<size_t> pos, neg;
      for (size_t i = 0; i < train_y.size(); ++i) (train_y[i] ? pos : neg).push_back(i);
      auto& minority = pos.size() < neg.size() ? pos : neg;
      const size_t target = std::max(pos.size(), neg.size());
      for (size_t k = minority.size(); k < target && !minority.empty(); ++k) {
        const size_t pick = minority[rng.next() % minority.size()];
        train_x.push_back(train_x[pick]);
        train_y.push_back(train_y[pick]);
      }
    }
    std::vector<double> mean, scale;
    fitNormalisation(train_x, &mean, &scale);
    TrainParams p = params;
    p.seed = mix64(params.seed + rep);
    const auto model = fit(toMat(train_x, mean, scale), train_y, p);
    const Scores s = score(predictWith(model, params.kind, toMat(test_x, mean, scale)), test_y);
    acc[rep] = s.accuracy, sens[rep] = s.sensitivity, spec[rep] = s.specificity, auc[rep] = s.auc;
  };
  const int threads = std::clamp(params.threads, 1, 256);
  // glibc trims freed memory eagerly outside the main thread; OpenCV's training then spends most of its
  // time in page faults (measured 5x slower). Process-wide, once: keep freed memory for reuse.
  static std::once_flag malloc_tuned;
  std::call_once(malloc_tuned, [] {
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
  });
  parallelFor(repeats, threads, [&](int, std::int64_t rep) { one(static_cast<int>(rep)); });
  Evaluation e;
  e.accuracy = summarise(acc), e.sensitivity = summarise(sens), e.specificity = summarise(spec);
  e.auc = summarise(auc);
  e.repeats = repeats;
  e.test_fraction = test_fraction;
  e.samples = static_cast<std::int64_t>(n);
  return e;
}

Model trainModel(const Dataset& data, const TrainParams& params, const Evaluation& evaluation) {
  validateTrainParams(params);
  Model m;
  m.robot = data.robot;
  m.footprint = data.footprint;
  m.kind = params.kind;
  m.feature_names = data.feature_names;
  m.params = params;
  m.evaluation = evaluation;
  m.data_source = data.source;
  m.terrain_resolution_m = data.terrain_resolution_m;
  m.data_rows = static_cast<std::int64_t>(data.x.size());
  m.data_positives = data.positives();
  m.data_excluded_sim_error = data.excluded_sim_error;
  m.data_excluded_invalid = data.excluded_invalid;
  std::vector<std::vector<double>> x = data.x;
  std::vector<int> y = data.y;
  fitNormalisation(x, &m.mean, &m.scale);
  m.opencv_model = serialise(fit(toMat(x, m.mean, m.scale), y, params));
  if (params.calibration_folds >= 2 && data.x.size() >= static_cast<size_t>(4 * params.calibration_folds)) {
    const std::vector<double> oof = outOfFoldPredictions(data, params, params.calibration_folds);
    m.calibration = fitPlatt(oof, data.y);
    m.calibration_folds = params.calibration_folds;
    m.calibration_source = "out_of_fold";
    m.calibration_rows = static_cast<std::int64_t>(oof.size());
    m.calibration_ece_raw = reliability(oof, data.y).ece;
    std::vector<double> calibrated(oof.size());
    for (size_t i = 0; i < oof.size(); ++i) calibrated[i] = m.calibration.apply(oof[i]);
    m.calibration_ece = reliability(calibrated, data.y).ece;
  }
  return m;
}

std::vector<double> outOfFoldPredictions(const Dataset& data, const TrainParams& params, int folds) {
  const size_t n = data.x.size();
  if (folds < 2 || n < static_cast<size_t>(2 * folds))
    throw ModelError("too few samples (" + std::to_string(n) + ") for " + std::to_string(folds) + " calibration folds");
  SplitRng rng{mix64(params.seed) ^ 0xca11b4a7eULL};
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  for (size_t i = n; i > 1; --i) std::swap(idx[i - 1], idx[rng.next() % i]);
  std::vector<double> out(n, 0.0);
  for (int f = 0; f < folds; ++f) {
    std::vector<std::vector<double>> train_x, test_x;
    std::vector<int> train_y;
    std::vector<size_t> test_rows;
    for (size_t k = 0; k < n; ++k) {
      if (static_cast<int>(k % folds) == f) {
        test_x.push_back(data.x[idx[k]]);
        test_rows.push_back(idx[k]);
      } else {
        train_x.push_back(data.x[idx[k]]);
        train_y.push_back(data.y[idx[k]]);
      }
    }
    std::vector<double> mean, scale;
    fitNormalisation(train_x, &mean, &scale);
    TrainParams p = params;
    p.seed = mix64(params.seed + 0x0f01d + f);
    const auto model = fit(toMat(train_x, mean, scale), train_y, p);
    const std::vector<double> pred = predictWith(model, params.kind, toMat(test_x, mean, scale));
    for (size_t k = 0; k < pred.size(); ++k) out[test_rows[k]] = pred[k];
  }
  return out;
}

std::vector<double> Model::predictRaw(const std::vector<std::vector<double>>& rows) const {
  if (rows.empty()) return {};
  // Deserialising per call keeps Model a plain copyable value; callers batch their rows.
  return predictWith(deserialise(opencv_model, kind), kind, toMat(rows, mean, scale));
}

std::vector<double> Model::predict(const std::vector<std::vector<double>>& rows) const {
  std::vector<double> p = predictRaw(rows);
  if (!calibration.empty())
    for (double& v : p) v = calibration.apply(v);
  return p;
}

Evaluation evaluateModel(const Model& model, const Dataset& data) {
  if (model.robot != data.robot)
    throw ModelError("the model was trained for robot '" + model.robot + "', the data is from '" + data.robot + "'");
  if (model.feature_names != data.feature_names)
    throw ModelError("the model's features differ from the data's");
  // 1 µm: trials.csv keeps 9 significant digits, the store and the model every bit.
  if (std::abs(model.footprint.length_m - data.footprint.length_m) > 1e-6 ||
      std::abs(model.footprint.width_m - data.footprint.width_m) > 1e-6)
    throw ModelError("the model was trained for a " + std::to_string(model.footprint.length_m) + " x " +
                        std::to_string(model.footprint.width_m) + " m footprint, the data is from a " +
                        std::to_string(data.footprint.length_m) + " x " + std::to_string(data.footprint.width_m) +
                        " m one (the robot changed)");
  const Scores s = score(model.predict(data.x), data.y);
  Evaluation e;
  e.accuracy = {s.accuracy, 0}, e.sensitivity = {s.sensitivity, 0}, e.specificity = {s.specificity, 0};
  e.auc = {s.auc, 0};
  e.repeats = 1;
  e.samples = static_cast<std::int64_t>(data.x.size());
  return e;
}

void saveModel(const Model& m, const std::string& path) {
  json sweep = json::array();
  for (const auto& [setting, e] : m.sweep) sweep.push_back({{"setting", setting}, {"evaluation", evaluationJson(e)}});
  const json j{{"format", "travsim-model-1"},
               {"robot", m.robot},
               {"footprint_m", {m.footprint.length_m, m.footprint.width_m}},
               {"kind", modelKindName(m.kind)},
               {"features", m.feature_names},
               {"normalisation", {{"mean", m.mean}, {"scale", m.scale}}},
               {"parameters",
                {{"hidden", m.params.hidden}, {"max_depth", m.params.max_depth}, {"min_samples", m.params.min_samples},
                 {"cv_folds", m.params.cv_folds}, {"forest_trees", m.params.forest_trees},
                 {"mlp_iterations", m.params.mlp_iterations}, {"balance", m.params.balance}, {"seed", m.params.seed}}},
               {"metrics", evaluationJson(m.evaluation)},
               {"sweep", sweep},
               {"data",
                {{"source", m.data_source}, {"rows", m.data_rows}, {"positives", m.data_positives},
                 {"terrain_resolution_m", m.terrain_resolution_m},
                 {"excluded_sim_error", m.data_excluded_sim_error}, {"excluded_invalid", m.data_excluded_invalid}}},
               {"calibration",
                m.calibration.empty()
                    ? json(nullptr)
                    : json{{"method", calibrationMethodName(m.calibration.method)}, {"folds", m.calibration_folds}, {"a", m.calibration.a},
                           {"b", m.calibration.b}, {"k", m.calibration.k}, {"turn_exponent", m.calibration.turn_exponent},
                           {"ece_raw", m.calibration_ece_raw}, {"ece", m.calibration_ece},
                           {"source", m.calibration_source.empty() ? "out_of_fold" : m.calibration_source},
                           {"rows", m.calibration_rows}, {"failures", m.calibration_failures},
                           {"terrain", m.calibration_terrain}}},
               {"opencv_model", m.opencv_model},
               {"opencv_model_fnv1a", opencvChecksum(m.opencv_model)}};
  writeFileAtomically(path, j.dump(2) + "\n");
}

Model loadModel(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError(path + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw ModelError(path + ": corrupted model file (not JSON): " + e.what());
  }
  Model m;
  try {
    if (j.value("format", "") != "travsim-model-1") throw ModelError(path + ": not a travsim model file");
    m.robot = j.at("robot").get<std::string>();
    if (!j.contains("footprint_m"))
      throw ModelError(path + ": incomplete model file: no footprint_m (a model from another travsim version: "
                          "train it again)");
    const auto fp = j.at("footprint_m").get<std::vector<double>>();
    if (fp.size() != 2 || !(fp[0] > 0 && fp[1] > 0))
      throw ModelError(path + ": footprint_m must be [length, width], both positive");
    m.footprint = {fp[0], fp[1]};
    m.kind = parseModelKind(j.at("kind").get<std::string>());
    m.feature_names = j.at("features").get<std::vector<std::string>>();
    m.mean = j.at("normalisation").at("mean").get<std::vector<double>>();
    m.scale = j.at("normalisation").at("scale").get<std::vector<double>>();
    const json& p = j.at("parameters");
    m.params.kind = m.kind;
    m.params.hidden = wholeAt<int>(p, "hidden");
    m.params.max_depth = wholeAt<int>(p, "max_depth");
    m.params.min_samples = wholeAt<int>(p, "min_samples");
    m.params.seed = wholeAt<std::uint64_t>(p, "seed");
    m.evaluation = evaluationFrom(j.at("metrics"));
    m.data_source = j.at("data").at("source").get<std::string>();
    m.terrain_resolution_m = j.at("data").value("terrain_resolution_m", 0.0);
    m.data_rows = wholeAt<std::int64_t>(j.at("data"), "rows");
    m.opencv_model = j.at("opencv_model").get<std::string>();
    // OpenCV parses its stored models without checking them (a changed split index crashed predict,
    // found by fuzz_model): the checksum written with the model must still hold.
    if (!j.contains("opencv_model_fnv1a"))
      throw ModelError(path + ": no checksum of its OpenCV model (written by an older travsim): train it again");
    if (j.at("opencv_model_fnv1a").get<std::string>() != opencvChecksum(m.opencv_model))
      throw ModelError(path + ": the stored OpenCV model does not match its checksum: the file was changed or corrupted; "
                       "train it again");
    if (j.contains("calibration") && !j["calibration"].is_null()) {
      const json& c = j["calibration"];
      const std::string method = c.value("method", "");
      if (method != "platt" && method != "power")
        throw ModelError(path + ": calibration.method must be \"platt\" or \"power\", got \"" + method + "\"");
      m.calibration.method = method == "power" ? Calibration::Method::Power : Calibration::Method::Platt;
      m.calibration.a = c.at("a").get<double>();
      m.calibration.b = c.at("b").get<double>();
      m.calibration.turn_exponent = c.value("turn_exponent", 1.0);  // absent: fitted before entry turns counted
      m.calibration.k = c.value("k", 1.0);                          // absent: fitted linear in -ln p
      m.calibration.fitted = true;
      m.calibration_folds = c.contains("folds") ? wholeAt<int>(c, "folds") : 0;
      m.calibration_ece_raw = c.value("ece_raw", 0.0);
      m.calibration_ece = c.value("ece", 0.0);
      m.calibration_source = c.value("source", std::string("out_of_fold"));
      m.calibration_rows = c.contains("rows") ? wholeAt<std::int64_t>(c, "rows") : 0;
      m.calibration_failures = c.contains("failures") ? wholeAt<std::int64_t>(c, "failures") : 0;
      m.calibration_terrain = c.value("terrain", std::string());
      if (!(std::isfinite(m.calibration.a) && m.calibration.a > 0 && std::isfinite(m.calibration.b)))
        throw ModelError(path + ": calibration a must be finite and positive, b finite");
      if (!(std::isfinite(m.calibration.k) && m.calibration.k > 0 && m.calibration.k <= 100))
        throw ModelError(path + ": calibration k must be finite and in (0, 100]");
      if (!(std::isfinite(m.calibration.turn_exponent) && m.calibration.turn_exponent >= 1))
        throw ModelError(path + ": calibration turn_exponent must be finite and >= 1");
      if (m.calibration.method == Calibration::Method::Power && !(m.calibration.b >= 0))
        throw ModelError(path + ": a power calibration's b must be >= 0 (it is a failure log-rate)");
    }
  } catch (const json::exception& e) {
    throw ModelError(path + ": incomplete model file: " + e.what());
  }
  if (m.mean.size() != m.feature_names.size() || m.scale.size() != m.feature_names.size())
    throw ModelError(path + ": normalisation does not match the feature list");
  // Numbers a trained model cannot hold: they gave non-finite inputs, on which evaluate never ended and
  // map wrote a constant map. Features are metres and radians, so |mean| and scale stay far below 1e6.
  for (size_t i = 0; i < m.mean.size(); ++i) {
    const std::string where = path + ": normalisation of feature " + m.feature_names[i] + ": ";
    if (!(std::isfinite(m.mean[i]) && std::abs(m.mean[i]) <= 1e6))
      throw ModelError(where + "mean " + std::to_string(m.mean[i]) + " is not a finite number within +-1e6");
    if (!(std::isfinite(m.scale[i]) && m.scale[i] >= 1e-12 && m.scale[i] <= 1e6))
      throw ModelError(where + "scale " + std::to_string(m.scale[i]) + " is outside [1e-12, 1e6]");
  }
  if (m.feature_names.empty()) throw ModelError(path + ": the model has no features");
  try {
    deserialise(m.opencv_model, m.kind);
    // One prediction at the training mean: a model whose layers do not fit its features, or whose
    // weights are not numbers, fails here and not in the middle of a map.
    const double p = m.predictRaw({m.mean}).at(0);
    if (!(p >= 0 && p <= 1)) throw ModelError(path + ": the stored model predicts " + std::to_string(p) + " at the mean input");
  } catch (const cv::Exception& e) {
    throw ModelError(path + ": the stored OpenCV model is corrupt: " + e.what());
  }
  return m;
}

}  // namespace travsim::label
