/* granwave total-shear plugin (GPL-2.0, as LAMMPS): fix wall/gran/total. */

#include "fix_wall_gran_total.h"
#include "total_shear.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "memory.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG = 1.0e20;
static constexpr double PI = 3.14159265358979323846;
// a stored displacement is turned back into the tangent plane only when its normal part
// matters against the Coulomb force (as wall/gran's linear_history does)
static constexpr double EPSILON = 1.0e-10;

FixWallGranTotal::FixWallGranTotal(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), wiggle(0), waxis(1), amplitude(0.0), wfreq(0.0), rescale(0), dt(0.0),
    shear(nullptr)
{
  if (narg < 10) utils::missing_cmd_args(FLERR, "fix wall/gran/total", error);
  if (!atom->omega_flag || !atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "fix wall/gran/total requires atom attributes radius, rmass, omega");
  kn = utils::numeric(FLERR, arg[3], false, lmp);
  gamman = utils::numeric(FLERR, arg[4], false, lmp);
  kt = utils::numeric(FLERR, arg[5], false, lmp);
  xmu = utils::numeric(FLERR, arg[6], false, lmp);
  if (kn < 0.0 || gamman < 0.0 || kt <= 0.0 || xmu < 0.0)
    error->all(FLERR, "fix wall/gran/total: k_n, gamma_n, mu >= 0 and k_t > 0 are required");

  if (strcmp(arg[7], "xplane") == 0) axis = 0;
  else if (strcmp(arg[7], "yplane") == 0) axis = 1;
  else error->all(FLERR, "fix wall/gran/total: wall {} (use xplane or yplane)", arg[7]);
  lo = strcmp(arg[8], "NULL") == 0 ? -BIG : utils::numeric(FLERR, arg[8], false, lmp);
  hi = strcmp(arg[9], "NULL") == 0 ? BIG : utils::numeric(FLERR, arg[9], false, lmp);
  if ((axis == 0 && domain->xperiodic) || (axis == 1 && domain->yperiodic))
    error->all(FLERR, "fix wall/gran/total: a wall in a periodic dimension");

  for (int iarg = 10; iarg < narg; iarg++) {
    if (strcmp(arg[iarg], "wiggle") == 0 && iarg + 3 < narg) {
      if (strcmp(arg[iarg + 1], "x") == 0) waxis = 0;
      else if (strcmp(arg[iarg + 1], "y") == 0) waxis = 1;
      else error->all(FLERR, "fix wall/gran/total: wiggle {} (use x or y)", arg[iarg + 1]);
      amplitude = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      wfreq = 2.0 * PI / utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      wiggle = 1;
      iarg += 3;
    } else if (strcmp(arg[iarg], "history") == 0 && iarg + 1 < narg) {
      rescale = TotalShear::history_rescales("fix wall/gran/total", arg[++iarg], error);
    } else {
      error->all(FLERR, "fix wall/gran/total: unknown keyword {}", arg[iarg]);
    }
  }

  restart_peratom = 1;
  create_attribute = 1;
  FixWallGranTotal::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) shear[i][0] = shear[i][1] = shear[i][2] = 0.0;
  time_origin = update->ntimestep;
}

FixWallGranTotal::~FixWallGranTotal()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(shear);
}

int FixWallGranTotal::setmask()
{
  return POST_FORCE;
}

void FixWallGranTotal::init()
{
  dt = update->dt;
}

void FixWallGranTotal::setup(int vflag)
{
  post_force(vflag);
}

void FixWallGranTotal::post_force(int /*vflag*/)
{
  // the history is not advanced while setup() computes the forces of the current state
  const int history_update = update->setupflag ? 0 : 1;

  double wlo = lo, whi = hi;
  double vwall[3] = {0.0, 0.0, 0.0};
  if (wiggle) {
    const double arg = wfreq * (update->ntimestep - time_origin) * dt;
    if (axis == waxis) {
      wlo = lo + amplitude - amplitude * cos(arg);
      whi = hi + amplitude - amplitude * cos(arg);
    }
    vwall[waxis] = amplitude * wfreq * sin(arg);
  }

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;

  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double *h = shear[i];

    // signed distance from the nearer wall
    double d[3] = {0.0, 0.0, 0.0};
    const double del1 = x[i][axis] - wlo;
    const double del2 = whi - x[i][axis];
    d[axis] = del1 < del2 ? del1 : -del2;
    const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const double radi = radius[i];
    if (!(rsq < radi * radi)) {
      h[0] = h[1] = h[2] = 0.0;    // apart: the contact is over
      continue;
    }

    const double r = sqrt(rsq);
    const double rinv = 1.0 / r;
    const double delta = radi - r;
    double n[3];
    for (int k = 0; k < 3; k++) n[k] = rinv * d[k];

    // relative velocity, its normal and tangential parts, and at the contact point
    double vr[3], vt[3], wr[3], vtr[3];
    for (int k = 0; k < 3; k++) vr[k] = v[i][k] - vwall[k];
    const double vnnr = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
    for (int k = 0; k < 3; k++) vt[k] = vr[k] - vnnr * n[k];
    for (int k = 0; k < 3; k++) wr[k] = radi * omega[i][k];
    vtr[0] = vt[0] - (wr[1] * n[2] - wr[2] * n[1]);
    vtr[1] = vt[1] - (wr[2] * n[0] - wr[0] * n[2]);
    vtr[2] = vt[2] - (wr[0] * n[1] - wr[1] * n[0]);

    // normal force: Hookean spring and dashpot scaled by the disk's mass
    const double fntot = kn * delta + -(gamman * rmass[i]) * vnnr;
    const double fscrit = fabs(fntot) * xmu;

    if (history_update) {
      const double rsht = h[0] * n[0] + h[1] * n[1] + h[2] * n[2];
      if (fabs(rsht) * kt > EPSILON * fscrit) {
        const double shrmag = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        for (int k = 0; k < 3; k++) h[k] = h[k] - rsht * n[k];
        const double prjmag = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        const double keep = prjmag > 0 ? shrmag / prjmag : 0;
        for (int k = 0; k < 3; k++) h[k] = keep * h[k];
      }
      for (int k = 0; k < 3; k++) h[k] = h[k] + dt * vtr[k];
    }

    // shear force, capped at mu |F_n|; only LAMMPS's rule rescales the displacement (in
    // wall/gran's arithmetic, not the pair style's: total_shear.h says why)
    double fs[3];
    for (int k = 0; k < 3; k++) fs[k] = -kt * h[k];
    const double magfs = sqrt(fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]);
    if (magfs > fscrit) {
      const double shrmag = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
      if (shrmag != 0.0) {
        const double scale = fscrit * (1.0 / magfs);
        if (rescale)
          for (int k = 0; k < 3; k++) h[k] = (-1.0 / kt) * (scale * fs[k]);
        for (int k = 0; k < 3; k++) fs[k] = scale * fs[k];
      } else {
        fs[0] = fs[1] = fs[2] = 0.0;
      }
    }

    // force, and the torque -a_i (n x F_t)
    double t[3];
    t[0] = n[1] * fs[2] - n[2] * fs[1];
    t[1] = n[2] * fs[0] - n[0] * fs[2];
    t[2] = n[0] * fs[1] - n[1] * fs[0];
    for (int k = 0; k < 3; k++) {
      f[i][k] += fntot * n[k] + fs[k];
      torque[i][k] += radi * (-1.0 * t[k]);
    }
  }
}

void FixWallGranTotal::reset_dt()
{
  dt = update->dt;
}

void FixWallGranTotal::grow_arrays(int nmax)
{
  memory->grow(shear, nmax, 3, "wall/gran/total:shear");
}

void FixWallGranTotal::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < 3; k++) shear[j][k] = shear[i][k];
}

void FixWallGranTotal::set_arrays(int i)
{
  shear[i][0] = shear[i][1] = shear[i][2] = 0.0;
}

int FixWallGranTotal::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < 3; k++) buf[k] = shear[i][k];
  return 3;
}

int FixWallGranTotal::unpack_exchange(int i, double *buf)
{
  for (int k = 0; k < 3; k++) shear[i][k] = buf[k];
  return 3;
}

int FixWallGranTotal::pack_restart(int i, double *buf)
{
  buf[0] = 4;    // this fix's count of values, as atom->extra's convention asks
  for (int k = 0; k < 3; k++) buf[k + 1] = shear[i][k];
  return 4;
}

void FixWallGranTotal::unpack_restart(int i, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[i][m]);
  for (int k = 0; k < 3; k++) shear[i][k] = extra[i][m + 1 + k];
}

int FixWallGranTotal::size_restart(int /*i*/)
{
  return 4;
}

int FixWallGranTotal::maxsize_restart()
{
  return 4;
}

double FixWallGranTotal::memory_usage()
{
  return (double) atom->nmax * 3 * sizeof(double);
}
