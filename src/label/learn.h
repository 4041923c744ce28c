// Learned traversability models (OpenCV ml): MLP, decision tree, random forest, with the paper's
// evaluation (accuracy, sensitivity, specificity, ROC AUC as mean ± std over random splits).
//
// Positive class = success. Inputs are the transition features plus `diagonal` (1 for NE/SE/SW/NW),
// z-score normalised with statistics of the training split (stored in the model). Every model
// predicts a probability of success in [0, 1]: MLP output (tanh-like, targets ±0.95) mapped to [0, 1];
// trees and forests regress the 0/1 outcome, so a leaf holds the fraction of successes it saw.
#pragma once

#include "label/calibration.h"
#include "label/store.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace travsim::label {

/// Rows ready for learning.
struct Dataset {
  std::string robot, source;
  terrain::Footprint footprint;            ///< the robot's, which the footprint features were computed with
  std::vector<std::string> feature_names;  ///< model inputs, in column order
  std::vector<std::vector<double>> x;      ///< one row per usable trial
  std::vector<int> y;                      ///< 1 success, 0 failure
  std::int64_t excluded_sim_error = 0;     ///< sim_error rows, never learned from
  std::int64_t excluded_invalid = 0;       ///< rows whose features are unknown (NaN)
  /// Cell size of the campaign's terrain (from its manifest.json; 0: unknown, e.g. a CSV alone).
  double terrain_resolution_m = 0;
  std::int64_t positives() const;
};

/// The model inputs travsim uses (transition features without max_step_m, nan_fraction and the entry
/// features, plus `diagonal`), and with entry turns the ground of that entry (`entry_pitch_rad`,
/// `entry_roll_rad`, `entry_rise_m`: terrain's entry features of the turn) and `entry_turn_steps` last:
/// the approach trial's turn in 45 deg steps (-1, 0, +1; sim::approachTurnFromSeed). A campaign of approach trials gives a dataset, and so a
/// model, with it; a campaign of centre starts, without (it never saw a turn).
inline constexpr const char* kEntryTurnFeature = "entry_turn_steps";
const std::vector<std::string>& modelFeatureNames(bool entry_turns = false);
/// Whether inputs in this order end with the entry turn.
bool hasEntryTurns(const std::vector<std::string>& feature_names);
/// Inputs of one transition in modelFeatureNames() order, from terrain::featureNames() values; with
/// entry_turn_steps, in modelFeatureNames(true) order. Throws ModelError on a turn no trial measures
/// (|steps| > 1).
std::vector<double> modelInputs(const std::vector<double>& transition_features, terrain::Direction dir,
                                std::optional<int> entry_turn_steps = std::nullopt);

/// Loads a campaign directory (trials.sqlite, else trials.csv) or a trials CSV. Throws ModelError:
/// missing file, missing columns (named), non-numeric cells (line and column), no usable rows,
/// only one class.
Dataset loadDataset(const std::string& dir_or_csv);
/// The same without the usability check (rows of one class, or none): a part to merge with others,
/// such as a refinement round whose trials all succeeded.
Dataset loadDatasetPart(const std::string& dir_or_csv);

/// The rows of several datasets of one robot (e.g. a campaign and its refinement rounds), in order.
/// Throws ModelError when robots, footprints or features differ.
Dataset mergeDatasets(const std::vector<Dataset>& parts);

enum class ModelKind { Mlp, Tree, Forest };
ModelKind parseModelKind(const std::string& name);  ///< throws ModelError
const char* modelKindName(ModelKind k);

struct TrainParams {
  ModelKind kind = ModelKind::Mlp;
  int hidden = 10;          ///< MLP hidden neurons
  int max_depth = 8;        ///< tree / forest depth
  int min_samples = 10;     ///< tree / forest: smallest node that is split
  int cv_folds = 0;         ///< tree: cross-validated pruning folds (0 = none)
  int forest_trees = 50;
  /// RPROP iterations. 100, not more: on 2,000-trial campaigns the held-out accuracy peaks near 100
  /// and longer training fits the trials' noise (asguard 0.879 at 100, 0.873 at 300; summit_xl 0.894, 0.886).
  int mlp_iterations = 100;
  bool balance = false;     ///< oversample the minority class in each training split
  int threads = 1;          ///< evaluateBySplits: splits trained at once (same numbers with any count)
  /// trainModel: folds of the out-of-fold predictions the isotonic calibration is fitted on (0: none).
  int calibration_folds = 0;
  std::uint64_t seed = 0;
};

struct Metric {
  double mean = 0, std = 0;
};
struct Evaluation {
  Metric accuracy, sensitivity, specificity, auc;
  int repeats = 0;
  double test_fraction = 0;
  std::int64_t samples = 0;
};

/// A trained model with everything needed to use and to trust it.
struct Model {
  std::string robot;
  terrain::Footprint footprint;     ///< the robot's: maps compute the footprint features with it
  ModelKind kind = ModelKind::Mlp;
  std::vector<std::string> feature_names;
  std::vector<double> mean, scale;  ///< z-score: (x - mean) / scale
  TrainParams params;
  Evaluation evaluation;            ///< of the training campaign, over repeated splits
  std::string data_source;
  double terrain_resolution_m = 0;  ///< of the training campaign's terrain (0: unknown)
  std::int64_t data_rows = 0, data_positives = 0, data_excluded_sim_error = 0, data_excluded_invalid = 0;
  std::string opencv_model;         ///< the OpenCV model, serialised (YAML)
  std::vector<std::pair<int, Evaluation>> sweep;  ///< setting -> evaluation, when swept
  /// Applied to every prediction (empty: raw outputs). Fitted on out-of-fold predictions of the
  /// training rows, so on rows no fold's model trained on.
  Calibration calibration;
  int calibration_folds = 0;
  double calibration_ece_raw = 0;  ///< out-of-fold ECE of the raw outputs (10 bins)
  double calibration_ece = 0;      ///< the same predictions after calibration (in-sample for the two parameters)
  /// "out_of_fold" (train --calibration-folds) or "closed_loop" (app::calibrateClosedLoop: fitted on
  /// the transitions driven along replayed paths), with the rows it was fitted on and where.
  std::string calibration_source;
  std::int64_t calibration_rows = 0, calibration_failures = 0;
  std::string calibration_terrain;

  bool knowsEntryTurns() const { return hasEntryTurns(feature_names); }
  /// Calibrated probabilities of success for rows of inputs (feature_names order).
  std::vector<double> predict(const std::vector<std::vector<double>>& rows) const;
  /// The classifier's own outputs, before calibration.
  std::vector<double> predictRaw(const std::vector<std::vector<double>>& rows) const;
};

/// Throws ModelError naming the flag for parameters a model cannot be trained with (an MLP hidden
/// layer under 2 neurons, depth outside [1, 64], ...). evaluateBySplits and trainModel call it.
void validateTrainParams(const TrainParams& params);

/// Mean ± std of the metrics over `repeats` seeded random splits (test_fraction held out).
Evaluation evaluateBySplits(const Dataset& data, const TrainParams& params, int repeats, double test_fraction);

/// Trains on every row of `data` (normalisation from all rows) and attaches `evaluation`.
Model trainModel(const Dataset& data, const TrainParams& params, const Evaluation& evaluation);

/// Out-of-fold predictions: every row predicted by a model trained on the other folds (raw outputs).
std::vector<double> outOfFoldPredictions(const Dataset& data, const TrainParams& params, int folds);

/// Metrics of a trained model on a dataset (repeats = 1, std = 0). Throws ModelError when the model
/// was made for another robot or other features.
Evaluation evaluateModel(const Model& model, const Dataset& data);

/// A warning when `terrain`'s cell size differs by more than 1 % from the one the model's campaign ran
/// on (features depend on it); nothing when they match or the model does not record it.
std::optional<std::string> resolutionMismatch(const Model& model, const terrain::Heightmap& terrain);

/// JSON model file (see README). Throws ModelError on unreadable, corrupt or incomplete files.
void saveModel(const Model& model, const std::string& path);
Model loadModel(const std::string& path);

}  // namespace travsim::label
