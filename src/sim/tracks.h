// Tracks in MuJoCo 2.2.2, which has no moving surfaces: the belt-velocity contact method.
//
// A track (or flipper belt) is one convex geom whose MJCF `user` value names its belt: 1 = left,
// 2 = right. Before every constraint solve, a global control callback shifts the reference
// acceleration of both friction rows of every contact on such a geom by B * v, where B is the row's
// damping term (efc_KBIP) and v the belt's surface velocity projected on the row's tangent. The solver
// then drives the contact's tangential slip toward the belt speed instead of toward zero: the geom
// behaves like a belt running at the speed stored in mjData::userdata[belt - 1] (m/s, positive =
// forward). The belt direction at a contact is (the geom's body lateral axis) x (contact normal), so
// a riser touched by the front of a track is driven upward, as a real belt climbs it.
// The belts are torque-limited like real track motors: after every step updateBelts() sums each belt's
// tangential contact force, and the belt speed the callback uses (userdata[2..3]) follows the
// commanded speed (userdata[0..1]) through a velocity servo whose force is clamped to the limit,
// acting on the belt's reflected inertia. Without the limit a belt pressed on a riser climbs any wall
// friction allows.
// Needs cone="elliptic" (pyramidal rows mix normal and friction) and <size nuserdata="4" nuser_geom="2">.
#pragma once

#include <mujoco/mujoco.h>

namespace travsim::sim {

/// Installs the belt callback as mjcb_control (once per process). Models without belt geoms
/// (nuser_geom == 0) are untouched, so it is safe to install for every robot.
void installBeltCallback();

/// True when the model has belt geoms and room for their speeds.
bool hasBelts(const mjModel* m);

/// Sets the commanded belt surface speeds (m/s).
void setBeltSpeeds(const mjModel* m, mjData* d, double left_mps, double right_mps);

/// Drive limits of the belts of one robot.
struct BeltDrive {
  double max_force_n = 1e9;     ///< per side, along the belt
  double inertia_kg = 30;       ///< belt + motor inertia reflected to the belt surface
  double response_s = 0.05;     ///< time constant of the belt speed servo
};

/// Advances the belt speeds by one time step from the contact forces of the step just taken.
void updateBelts(const mjModel* m, mjData* d, const BeltDrive& drive);

/// Tangential force (N) each belt exerted on the robot along its belt direction in the last step.
void beltForces(const mjModel* m, const mjData* d, double* left_n, double* right_n);

}  // namespace travsim::sim
