#include "plan/continuous.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace travsim::plan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Calls fn(tile, length) for every tile the segment a-b passes through, in order, with the length of
// the segment inside it (a grid walk over tile edges, so no tile is skipped, however small the cut).
template <typename F>
void forEachTilePiece(const MapFrame& f, Waypoint a, Waypoint b, F fn) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  if (len == 0) {
    fn(f.tileAt(a.x, a.y), 0.0);
    return;
  }
  // Work in tile units: u east from the west edge, v south from the north edge.
  const double u0 = a.x / f.tile_m, v0 = (f.terrain_height_m - a.y) / f.tile_m;
  const double du = (b.x - a.x) / f.tile_m, dv = -(b.y - a.y) / f.tile_m;
  double t = 0;
  while (t < 1.0 - 1e-12) {
    const double um = u0 + (t + 1e-9) * du, vm = v0 + (t + 1e-9) * dv;
    const Tile tile{static_cast<int>(std::floor(vm)), static_cast<int>(std::floor(um))};
    double tu = 1.0, tv = 1.0;
    if (du > 0) tu = (std::floor(um) + 1 - u0) / du;
    if (du < 0) tu = (std::floor(um) - u0) / du;
    if (dv > 0) tv = (std::floor(vm) + 1 - v0) / dv;
    if (dv < 0) tv = (std::floor(vm) - v0) / dv;
    const double next = std::min({tu, tv, 1.0});
    // A path through a tile corner touches the two other tiles at a point only: not a crossing.
    if (next - t > 1e-7) fn(tile, (next - t) * len);
    t = std::max(next, t + 1e-9);
  }
}

// Index (kDirections order) of a neighbour offset, -1 if the tiles are not neighbours.
int offsetDirection(Tile from, Tile to) {
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    if (from.row + o[0] == to.row && from.col + o[1] == to.col) return d;
  }
  return -1;
}

// Cost of a straight motion = the graph cost of the tile transitions it makes, so a path through
// tile centres costs exactly what Dijkstra charges; kInf if a transition is impassable or leaves the grid.
double segmentCost(const CostGrid& g, const MapFrame& f, const CostModel&, Waypoint a, Waypoint b) {
  double cost = 0;
  bool first = true;
  Tile prev{};
  forEachTilePiece(f, a, b, [&](Tile tile, double) {
    if (cost == kInf) return;
    if (!f.contains(tile)) {
      cost = kInf;
      return;
    }
    if (!first && !(tile == prev)) {
      const int d = offsetDirection(prev, tile);
      const float c = d < 0 ? std::numeric_limits<float>::infinity() : g.cost[(static_cast<size_t>(prev.row) * g.cols + prev.col) * 8 + d];
      cost = std::isfinite(c) ? cost + c : kInf;
    }
    first = false;
    prev = tile;
  });
  return cost;
}

Waypoint toWaypoint(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1]};
}

class FieldObjective : public ob::OptimizationObjective {
 public:
  FieldObjective(const ob::SpaceInformationPtr& si, const CostGrid& g, const MapFrame& f, const CostModel& m)
      : ob::OptimizationObjective(si), g_(g), f_(f), m_(m) {
    description_ = "travsim map cost";
    setCostToGoHeuristic(&ob::goalRegionCostToGo);
  }
  ob::Cost stateCost(const ob::State*) const override { return identityCost(); }
  ob::Cost motionCost(const ob::State* a, const ob::State* b) const override {
    return ob::Cost(segmentCost(g_, f_, m_, toWaypoint(a), toWaypoint(b)));
  }
  // Transitions cost at least the distance between tile centres; the points may sit up to half a
  // tile diagonal from their centres: never an overestimate.
  ob::Cost motionCostHeuristic(const ob::State* a, const ob::State* b) const override {
    const Waypoint p = toWaypoint(a), q = toWaypoint(b);
    return ob::Cost(std::max(0.0, std::hypot(q.x - p.x, q.y - p.y) - std::sqrt(2.0) * f_.tile_m));
  }

 private:
  const CostGrid& g_;
  const MapFrame& f_;
  const CostModel& m_;
};

class FieldMotionValidator : public ob::MotionValidator {
 public:
  // symmetric: a motion is valid only if it is passable both ways, for planners whose roadmap edges
  // are undirected (PRM*); the field itself is directional (uphill and downhill differ).
  FieldMotionValidator(const ob::SpaceInformationPtr& si, const CostGrid& g, const MapFrame& f, const CostModel& m,
                       bool symmetric)
      : ob::MotionValidator(si), g_(g), f_(f), m_(m), symmetric_(symmetric) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const Waypoint p = toWaypoint(a), q = toWaypoint(b);
    return std::isfinite(segmentCost(g_, f_, m_, p, q)) && (!symmetric_ || std::isfinite(segmentCost(g_, f_, m_, q, p)));
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last) const override {
    if (checkMotion(a, b)) return true;
    last.second = 0.0;
    if (last.first) si_->copyState(last.first, a);
    return false;
  }

 private:
  const CostGrid& g_;
  const MapFrame& f_;
  const CostModel& m_;
  bool symmetric_;
};

}  // namespace

MapFrame mapFrame(const label::TraversabilityMaps& maps) {
  MapFrame f;
  f.tile_m = maps.tile_m;
  f.terrain_height_m = maps.terrain_height_m;
  f.rows = maps.geometry.rows;
  f.cols = maps.geometry.cols;
  return f;
}

Sampler parseSampler(const std::string& name) {
  if (name == "rrtstar") return Sampler::RrtStar;
  if (name == "prmstar") return Sampler::PrmStar;
  if (name == "informedrrtstar") return Sampler::InformedRrtStar;
  if (name == "bitstar") return Sampler::BitStar;
  throw std::invalid_argument("unknown sampling planner '" + name + "'");
}

const char* samplerName(Sampler s) {
  switch (s) {
    case Sampler::RrtStar: return "rrtstar";
    case Sampler::PrmStar: return "prmstar";
    case Sampler::InformedRrtStar: return "informedrrtstar";
    case Sampler::BitStar: return "bitstar";
  }
  return "?";
}

ContinuousPath scorePolyline(const CostGrid& g, const MapFrame& f, const CostModel& m,
                             const std::vector<Waypoint>& points) {
  ContinuousPath out;
  out.points = points;
  out.found = !points.empty();
  out.success_probability = 1.0;
  for (size_t i = 1; i < points.size(); ++i) {
    out.cost += segmentCost(g, f, m, points[i - 1], points[i]);
    out.length_m += std::hypot(points[i].x - points[i - 1].x, points[i].y - points[i - 1].y);
  }
  // Tiles crossed; each change of tile is one transition with its own p.
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    forEachTilePiece(f, points[i], points[i + 1], [&](Tile tile, double) {
      if (!out.tiles.empty() && out.tiles.back() == tile) return;
      if (!out.tiles.empty()) {
        const Tile prev = out.tiles.back();
        const int dir = offsetDirection(prev, tile);
        out.success_probability *=
            dir >= 0 && f.contains(prev) ? g.p[(static_cast<size_t>(prev.row) * g.cols + prev.col) * 8 + dir] : 0.f;
      }
      out.tiles.push_back(tile);
    });
  }
  if (points.size() == 1) out.tiles.push_back(f.tileAt(points[0].x, points[0].y));
  return out;
}

ContinuousPath planSampling(const CostGrid& g, const MapFrame& f, const CostModel& m, Sampler sampler, Waypoint start,
                            Waypoint goal, double time_s, unsigned seed) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed ? seed : 1);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, 0.0);
  bounds.setHigh(0, f.cols * f.tile_m);
  bounds.setLow(1, f.terrain_height_m - f.rows * f.tile_m);
  bounds.setHigh(1, f.terrain_height_m);
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  const ob::SpaceInformationPtr si = ss.getSpaceInformation();
  ss.setStateValidityChecker([&](const ob::State* s) {
    const Waypoint w = toWaypoint(s);
    const Tile t = f.tileAt(w.x, w.y);
    return f.contains(t) && !isBlocked(g, t);
  });
  si->setMotionValidator(std::make_shared<FieldMotionValidator>(si, g, f, m, sampler == Sampler::PrmStar));
  si->setup();
  auto objective = std::make_shared<FieldObjective>(si, g, f, m);
  ss.setOptimizationObjective(objective);
  ob::ScopedState<> s(space), t(space);
  s[0] = start.x, s[1] = start.y, t[0] = goal.x, t[1] = goal.y;
  ss.setStartAndGoalStates(s, t, 0.25 * f.tile_m);
  switch (sampler) {
    case Sampler::RrtStar: {
      auto p = std::make_shared<og::RRTstar>(si);
      p->setRange(3.0 * f.tile_m);
      ss.setPlanner(p);
      break;
    }
    case Sampler::PrmStar: ss.setPlanner(std::make_shared<og::PRMstar>(si)); break;
    case Sampler::InformedRrtStar: {
      auto p = std::make_shared<og::InformedRRTstar>(si);
      p->setRange(3.0 * f.tile_m);
      ss.setPlanner(p);
      break;
    }
    case Sampler::BitStar: ss.setPlanner(std::make_shared<og::BITstar>(si)); break;
  }
  ContinuousPath out;
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus status = ss.solve(ob::timedPlannerTerminationCondition(time_s));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // PRM* in OMPL 1.5 may flag an exact path as approximate: judge by where the path ends.
  const bool solved = status == ob::PlannerStatus::EXACT_SOLUTION || status == ob::PlannerStatus::APPROXIMATE_SOLUTION;
  std::vector<Waypoint> pts;
  if (solved) {
    og::PathGeometric path = ss.getSolutionPath();
    for (const ob::State* st : path.getStates()) pts.push_back(toWaypoint(st));
  }
  if (pts.empty() || std::hypot(pts.back().x - goal.x, pts.back().y - goal.y) > 0.25 * f.tile_m + 1e-6) {
    out.time_s = elapsed;
    return out;
  }
  out = scorePolyline(g, f, m, pts);
  out.time_s = elapsed;
  return out;
}

}  // namespace travsim::plan
