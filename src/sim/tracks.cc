#include "sim/tracks.h"

#include <algorithm>
#include <cmath>
#include <mutex>

namespace travsim::sim {
namespace {

bool beltModel(const mjModel* m) {
  return m->nuser_geom >= 1 && m->nuserdata >= 4 && m->opt.cone == mjCONE_ELLIPTIC;
}

// Calls f(contact, belt geom, belt index 0/1, belt direction) for every contact on a belt geom. The
// direction is (the y column of the geom's body frame) x (contact normal); the same formula holds
// whichever side of the contact the belt is on, since the normal and the relative velocity flip
// together.
template <typename Contact, typename F>
void forEachBeltContact(const mjModel* m, const mjData* d, Contact* contacts, F&& f) {
  for (int i = 0; i < d->ncon; ++i) {
    Contact& c = contacts[i];
    if (c.efc_address < 0 || c.dim < 3) continue;
    for (const int g : {c.geom1, c.geom2}) {
      const int belt = static_cast<int>(m->geom_user[g * m->nuser_geom]);
      if (belt != 1 && belt != 2) continue;
      const mjtNum* R = d->xmat + 9 * m->geom_bodyid[g];
      const mjtNum lat[3] = {R[1], R[4], R[7]};
      mjtNum dir[3];
      mju_cross(dir, lat, c.frame);
      f(c, g, belt - 1, dir);
      break;
    }
  }
}

// Turns the contact's tangent frame so that tangent 1 runs along the belt and tangent 2 across it,
// then gives the across direction its own (lower) friction: a track slides sideways more easily than
// along its grousers. Both friction rows had the same impedance (isotropic geoms), so rotating their
// Jacobian rows, velocities and references within the tangent plane is exact; the regulariser of the
// across row is rescaled as MuJoCo scales it for anisotropic friction (R ~ 1 / friction^2).
void alignWithBelt(const mjModel* m, mjData* d, mjContact& c, const mjtNum* dir, double lateral_ratio) {
  mjtNum* t1 = c.frame + 3;
  mjtNum* t2 = c.frame + 6;
  const double cs = mju_dot3(dir, t1), sn = mju_dot3(dir, t2);
  const double norm = std::hypot(cs, sn);
  if (norm < 1e-9) return;
  const double co = cs / norm, si = sn / norm;
  const int r1 = c.efc_address + 1, r2 = c.efc_address + 2;
  auto rotate = [&](mjtNum& a, mjtNum& b) {
    const mjtNum a2 = co * a + si * b, b2 = -si * a + co * b;
    a = a2, b = b2;
  };
  for (int j = 0; j < m->nv; ++j) rotate(d->efc_J[r1 * m->nv + j], d->efc_J[r2 * m->nv + j]);
  rotate(d->efc_vel[r1], d->efc_vel[r2]);
  rotate(d->efc_aref[r1], d->efc_aref[r2]);
  for (int k = 0; k < 3; ++k) rotate(t1[k], t2[k]);
  if (lateral_ratio > 0 && lateral_ratio < 1) {
    c.friction[1] = c.friction[0] * lateral_ratio;
    d->efc_R[r2] = d->efc_R[r1] / (lateral_ratio * lateral_ratio);
    d->efc_D[r2] = 1 / d->efc_R[r2];
  }
}

void beltCallback(const mjModel* m, mjData* d) {
  if (!beltModel(m)) return;
  // Rotating rows needs the dense Jacobian (small robots; MuJoCo's "auto" picks dense below 60 dofs).
  const bool anisotropic = m->nuser_geom >= 2 && !mj_isSparse(m);
  forEachBeltContact(m, d, d->contact, [&](mjContact& c, int g, int belt, const mjtNum* dir) {
    if (anisotropic) alignWithBelt(m, d, c, dir, m->geom_user[g * m->nuser_geom + 1]);
    const double speed = d->userdata[2 + belt];
    for (int k = 1; k <= 2; ++k) {
      const int row = c.efc_address + k;
      d->efc_aref[row] += d->efc_KBIP[4 * row + 1] * speed * mju_dot3(dir, c.frame + 3 * k);
    }
  });
}

}  // namespace

void installBeltCallback() {
  static std::once_flag once;
  std::call_once(once, [] { mjcb_control = beltCallback; });
}

bool hasBelts(const mjModel* m) {
  if (!beltModel(m)) return false;
  for (int g = 0; g < m->ngeom; ++g) {
    const int belt = static_cast<int>(m->geom_user[g * m->nuser_geom]);
    if (belt == 1 || belt == 2) return true;
  }
  return false;
}

void setBeltSpeeds(const mjModel* m, mjData* d, double left_mps, double right_mps) {
  if (m->nuserdata < 4) return;
  d->userdata[0] = left_mps;
  d->userdata[1] = right_mps;
}

void beltForces(const mjModel* m, const mjData* d, double* left_n, double* right_n) {
  double force[2] = {0, 0};
  if (beltModel(m))
    forEachBeltContact(m, d, d->contact, [&](const mjContact& c, int, int belt, const mjtNum* dir) {
      for (int k = 1; k <= 2; ++k) force[belt] += d->efc_force[c.efc_address + k] * mju_dot3(dir, c.frame + 3 * k);
    });
  *left_n = force[0];
  *right_n = force[1];
}

void updateBelts(const mjModel* m, mjData* d, const BeltDrive& drive) {
  if (!beltModel(m)) return;
  double load[2];
  beltForces(m, d, &load[0], &load[1]);
  const double dt = m->opt.timestep;
  for (int side = 0; side < 2; ++side) {
    double& v = d->userdata[2 + side];
    const double motor = std::clamp(drive.inertia_kg * (d->userdata[side] - v) / drive.response_s,
                                    -drive.max_force_n, drive.max_force_n);
    v += dt * (motor - load[side]) / drive.inertia_kg;
  }
}

}  // namespace travsim::sim
