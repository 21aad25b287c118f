/* granwave total-shear plugin (GPL-2.0, as LAMMPS): pair style gran/hooke/total.

   The kernel follows gran/hooke/history's arithmetic operation for operation, so that a
   contact that never reaches the Coulomb limit gets the same numbers to the last bit. */

#include "pair_gran_hooke_total.h"
#include "total_shear.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "fix_contact_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

PairGranHookeTotal::PairGranHookeTotal(LAMMPS *lmp) :
    Pair(lmp), kn(0.0), kt(0.0), gamman(0.0), gammat(0.0), xmu(0.0), dampflag(0),
    limit_damping(0), rescale(0), dt(0.0), freeze_group_bit(0), maxrad(nullptr),
    histories(nullptr)
{
  single_enable = 0;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
  history_id = "GRANWAVE_CONTACT_HISTORY" + std::to_string(instance_me);
}

PairGranHookeTotal::~PairGranHookeTotal()
{
  if (copymode) return;
  if (modify->get_fix_by_id(history_id)) modify->delete_fix(history_id);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    delete[] maxrad;
  }
}

void PairGranHookeTotal::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  // the history is not advanced while setup() computes the forces of the current state
  const int shearupdate = update->setupflag ? 0 : 1;

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  tagint *tag = atom->tag;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  FixContactHistory &hist = *histories;

  // the list is a newton-off half list: a pair with a ghost is listed on both sides, and
  // each side updates the contact record and the force of its own (owned) atom only
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const double xtmp = x[i][0], ytmp = x[i][1], ztmp = x[i][2];
    const double radi = radius[i];
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;

      if (rsq >= radsum * radsum) {
        // apart: the contact, if there was one, is over
        hist.forget(i, tag[j]);
        if (j < nlocal) hist.forget(j, tag[i]);
        continue;
      }

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double rsqinv = 1.0 / rsq;

      // relative translational velocity, its normal and tangential parts
      const double vr1 = v[i][0] - v[j][0];
      const double vr2 = v[i][1] - v[j][1];
      const double vr3 = v[i][2] - v[j][2];
      const double vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
      const double vn1 = delx * vnnr * rsqinv;
      const double vn2 = dely * vnnr * rsqinv;
      const double vn3 = delz * vnnr * rsqinv;
      const double vt1 = vr1 - vn1;
      const double vt2 = vr2 - vn2;
      const double vt3 = vr3 - vn3;

      // relative rotational velocity
      const double wr1 = (radi * omega[i][0] + radj * omega[j][0]) * rinv;
      const double wr2 = (radi * omega[i][1] + radj * omega[j][1]) * rinv;
      const double wr3 = (radi * omega[i][2] + radj * omega[j][2]) * rinv;

      // reduced mass; against a frozen atom, the other one's mass
      double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      if (mask[i] & freeze_group_bit) meff = rmass[j];
      if (mask[j] & freeze_group_bit) meff = rmass[i];

      // normal force: Hookean spring and mass-scaled dashpot
      const double damp = meff * gamman * vnnr * rsqinv;
      double ccel = kn * (radsum - r) * rinv - damp;
      if (limit_damping && (ccel < 0.0)) ccel = 0.0;

      // relative tangential velocity at the contact
      const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
      const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
      const double vtr3 = vt3 - (dely * wr1 - delx * wr2);

      // the contact's shear displacement, seen from i (none yet: a new contact)
      double none[3] = {0.0, 0.0, 0.0};
      double *shear = shearupdate ? hist.find_or_add(i, tag[j]) : hist.find(i, tag[j]);
      if (!shear) shear = none;

      if (shearupdate) {
        shear[0] += vtr1 * dt;
        shear[1] += vtr2 * dt;
        shear[2] += vtr3 * dt;
      }
      const double shrmag = sqrt(shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]);

      // keep it in the tangent plane as the contact normal turns
      const double rsht = (shear[0] * delx + shear[1] * dely + shear[2] * delz) * rsqinv;
      if (shearupdate) {
        shear[0] -= rsht * delx;
        shear[1] -= rsht * dely;
        shear[2] -= rsht * delz;
      }

      // tangential force: shear spring and tangential dashpot
      double fs1 = -(kt * shear[0] + meff * gammat * vtr1);
      double fs2 = -(kt * shear[1] + meff * gammat * vtr2);
      double fs3 = -(kt * shear[2] + meff * gammat * vtr3);

      // Coulomb limit: the force is capped at mu |F_n|. The source's rule leaves the
      // displacement as it is (it keeps growing while the contact slides and must come
      // back below mu |F_n| / k_t before the force leaves the cap); LAMMPS's rule
      // rescales it to the limit. In gran/hooke/history's arithmetic, not the wall's
      // (total_shear.h says why the step is not shared).
      const double fs = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
      const double fn = xmu * fabs(ccel * r);
      if (fs > fn) {
        if (shrmag != 0.0) {
          if (rescale) {
            shear[0] = (fn / fs) * (shear[0] + meff * gammat * vtr1 / kt) - meff * gammat * vtr1 / kt;
            shear[1] = (fn / fs) * (shear[1] + meff * gammat * vtr2 / kt) - meff * gammat * vtr2 / kt;
            shear[2] = (fn / fs) * (shear[2] + meff * gammat * vtr3 / kt) - meff * gammat * vtr3 / kt;
          }
          fs1 *= fn / fs;
          fs2 *= fn / fs;
          fs3 *= fn / fs;
        } else
          fs1 = fs2 = fs3 = 0.0;
      }

      // j holds the same contact with the opposite sign
      if (j < nlocal && shear != none) {
        double *mirror = hist.find_or_add(j, tag[i]);
        mirror[0] = -shear[0];
        mirror[1] = -shear[1];
        mirror[2] = -shear[2];
      }

      // forces and torques
      const double fx = delx * ccel + fs1;
      const double fy = dely * ccel + fs2;
      const double fz = delz * ccel + fs3;
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;

      const double tor1 = rinv * (dely * fs3 - delz * fs2);
      const double tor2 = rinv * (delz * fs1 - delx * fs3);
      const double tor3 = rinv * (delx * fs2 - dely * fs1);
      torque[i][0] -= radi * tor1;
      torque[i][1] -= radi * tor2;
      torque[i][2] -= radi * tor3;

      if (j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
        torque[j][0] -= radj * tor1;
        torque[j][1] -= radj * tor2;
        torque[j][2] -= radj * tor3;
      }

      if (evflag) ev_tally_xyz(i, j, nlocal, 0, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
}

void PairGranHookeTotal::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  maxrad = new double[n + 1];
}

void PairGranHookeTotal::settings(int narg, char **arg)
{
  if (narg < 6) error->all(FLERR, "Illegal pair_style {} command: needs 6 arguments", "gran/hooke/total");
  kn = utils::numeric(FLERR, arg[0], false, lmp);
  kt = strcmp(arg[1], "NULL") == 0 ? kn * 2.0 / 7.0 : utils::numeric(FLERR, arg[1], false, lmp);
  gamman = utils::numeric(FLERR, arg[2], false, lmp);
  gammat = strcmp(arg[3], "NULL") == 0 ? 0.5 * gamman : utils::numeric(FLERR, arg[3], false, lmp);
  xmu = utils::numeric(FLERR, arg[4], false, lmp);
  dampflag = utils::inumeric(FLERR, arg[5], false, lmp);
  if (dampflag == 0) gammat = 0.0;
  limit_damping = 0;
  rescale = 0;
  for (int iarg = 6; iarg < narg; iarg++) {
    if (strcmp(arg[iarg], "limit_damping") == 0) {
      limit_damping = 1;
    } else if (strcmp(arg[iarg], "history") == 0 && iarg + 1 < narg) {
      rescale = TotalShear::history_rescales("pair_style gran/hooke/total", arg[++iarg], error);
    } else {
      error->all(FLERR, "pair_style gran/hooke/total: unknown keyword {}", arg[iarg]);
    }
  }
  if (kn < 0.0 || kt <= 0.0 || gamman < 0.0 || gammat < 0.0 || xmu < 0.0 || xmu > 10000.0 ||
      dampflag < 0 || dampflag > 1)
    error->all(FLERR, "Illegal pair_style gran/hooke/total command");
}

void PairGranHookeTotal::coeff(int narg, char **arg)
{
  if (narg > 2) error->all(FLERR, "Incorrect args for pair coefficients");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

void PairGranHookeTotal::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag)
    error->all(FLERR, "Pair gran/hooke/total requires atom attributes radius, rmass, omega");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair gran/hooke/total requires ghost atoms store velocity");
  for (auto *fix : modify->get_fix_list())
    if (fix->rigid_flag) error->all(FLERR, "Pair gran/hooke/total does not support fix rigid");

  // a newton-off list: no reverse communication of contact records is needed
  neighbor->add_request(this, NeighConst::REQ_SIZE | NeighConst::REQ_NEWTON_OFF);
  dt = update->dt;

  // created on the first run; a restart file's records are restored into it then
  Fix *fix = modify->get_fix_by_id(history_id);
  if (!fix) fix = modify->add_fix(history_id + " all GRANWAVE/CONTACT/HISTORY");
  histories = dynamic_cast<FixContactHistory *>(fix);
  if (!histories) error->all(FLERR, "fix {} is not a granwave contact history", history_id);

  auto freeze = modify->get_fix_by_style("^freeze");
  freeze_group_bit = freeze.empty() ? 0 : freeze.front()->groupbit;

  // cutoff of each type pair: the sum of the largest radii of the two types
  const int ntypes = atom->ntypes;
  double *onerad = new double[ntypes + 1];
  for (int t = 0; t <= ntypes; t++) onerad[t] = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->radius[i] > onerad[atom->type[i]]) onerad[atom->type[i]] = atom->radius[i];
  MPI_Allreduce(&onerad[1], &maxrad[1], ntypes, MPI_DOUBLE, MPI_MAX, world);
  delete[] onerad;

  // ID-keyed records need one image of each partner within the cutoff
  double cutmax = 0.0;
  for (int t = 1; t <= ntypes; t++) cutmax = cutmax > 2.0 * maxrad[t] ? cutmax : 2.0 * maxrad[t];
  cutmax += neighbor->skin;
  const int periodic[3] = {domain->xperiodic, domain->yperiodic, domain->zperiodic};
  const double prd[3] = {domain->xprd, domain->yprd, domain->zprd};
  for (int d = 0; d < domain->dimension; d++)
    if (periodic[d] && prd[d] < 2.0 * cutmax)
      error->all(FLERR, "Pair gran/hooke/total: periodic box length {} < 2 x the neighbour "
                 "cutoff {}: a disk could touch two images of one partner", prd[d], cutmax);
}

double PairGranHookeTotal::init_one(int i, int j)
{
  if (!allocated) allocate();
  return maxrad[i] + maxrad[j];
}

void PairGranHookeTotal::write_restart_settings(FILE *fp)
{
  fwrite(&kn, sizeof(double), 1, fp);
  fwrite(&kt, sizeof(double), 1, fp);
  fwrite(&gamman, sizeof(double), 1, fp);
  fwrite(&gammat, sizeof(double), 1, fp);
  fwrite(&xmu, sizeof(double), 1, fp);
  fwrite(&dampflag, sizeof(int), 1, fp);
  fwrite(&limit_damping, sizeof(int), 1, fp);
  fwrite(&rescale, sizeof(int), 1, fp);
}

void PairGranHookeTotal::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &kn, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &kt, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &gamman, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &gammat, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &xmu, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &dampflag, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &limit_damping, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &rescale, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&kn, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&kt, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamman, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gammat, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&xmu, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&dampflag, 1, MPI_INT, 0, world);
  MPI_Bcast(&limit_damping, 1, MPI_INT, 0, world);
  MPI_Bcast(&rescale, 1, MPI_INT, 0, world);
}

void PairGranHookeTotal::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fwrite(&setflag[i][j], sizeof(int), 1, fp);
}

void PairGranHookeTotal::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (comm->me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
    }
}

void PairGranHookeTotal::reset_dt()
{
  dt = update->dt;
}
