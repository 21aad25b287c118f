/* granwave total-shear plugin (GPL-2.0, as LAMMPS): the disk-disk contact histories. */

#include "fix_contact_history.h"

#include "atom.h"
#include "error.h"
#include "memory.h"

using namespace LAMMPS_NS;

FixContactHistory::FixContactHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), npartner(nullptr), partner(nullptr), shear(nullptr)
{
  if (narg != 3) error->all(FLERR, "fix {} takes no arguments", style);
  if (!atom->tag_enable) error->all(FLERR, "fix {} needs atom IDs", style);
  restart_peratom = 1;
  create_attribute = 1;
  maxexchange = 1 + 4 * MAXTOUCH;
  FixContactHistory::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) npartner[i] = 0;
}

FixContactHistory::~FixContactHistory()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(shear);
}

double *FixContactHistory::find(int i, tagint other)
{
  for (int m = 0; m < npartner[i]; m++)
    if (partner[i][m] == other) return &shear[i][3 * m];
  return nullptr;
}

double *FixContactHistory::find_or_add(int i, tagint other)
{
  double *found = find(i, other);
  if (found) return found;
  const int m = npartner[i];
  if (m == MAXTOUCH)
    error->one(FLERR, "atom {} touches more than {} others: raise MAXTOUCH in {}",
               atom->tag[i], MAXTOUCH, __FILE__);
  partner[i][m] = other;
  double *s = &shear[i][3 * m];
  s[0] = s[1] = s[2] = 0.0;
  npartner[i] = m + 1;
  return s;
}

void FixContactHistory::forget(int i, tagint other)
{
  for (int m = 0; m < npartner[i]; m++) {
    if (partner[i][m] != other) continue;
    const int last = --npartner[i];    // the last record takes its place
    partner[i][m] = partner[i][last];
    for (int k = 0; k < 3; k++) shear[i][3 * m + k] = shear[i][3 * last + k];
    return;
  }
}

void FixContactHistory::grow_arrays(int nmax)
{
  memory->grow(npartner, nmax, "contact/history:npartner");
  memory->grow(partner, nmax, MAXTOUCH, "contact/history:partner");
  memory->grow(shear, nmax, 3 * MAXTOUCH, "contact/history:shear");
}

void FixContactHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  for (int m = 0; m < npartner[i]; m++) {
    partner[j][m] = partner[i][m];
    for (int k = 0; k < 3; k++) shear[j][3 * m + k] = shear[i][3 * m + k];
  }
}

void FixContactHistory::set_arrays(int i)
{
  npartner[i] = 0;
}

int FixContactHistory::pack_exchange(int i, double *buf)
{
  int n = 0;
  buf[n++] = npartner[i];
  for (int m = 0; m < npartner[i]; m++) {
    buf[n++] = ubuf(partner[i][m]).d;
    for (int k = 0; k < 3; k++) buf[n++] = shear[i][3 * m + k];
  }
  return n;
}

int FixContactHistory::unpack_exchange(int i, double *buf)
{
  int n = 0;
  npartner[i] = static_cast<int>(buf[n++]);
  for (int m = 0; m < npartner[i]; m++) {
    partner[i][m] = static_cast<tagint>(ubuf(buf[n++]).i);
    for (int k = 0; k < 3; k++) shear[i][3 * m + k] = buf[n++];
  }
  return n;
}

int FixContactHistory::pack_restart(int i, double *buf)
{
  // the first value is this fix's count of values, as atom->extra's convention asks
  const int n = pack_exchange(i, buf + 1);
  buf[0] = n + 1;
  return n + 1;
}

void FixContactHistory::unpack_restart(int i, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[i][m]);
  unpack_exchange(i, &extra[i][m + 1]);
}

int FixContactHistory::size_restart(int i)
{
  return 2 + 4 * npartner[i];
}

int FixContactHistory::maxsize_restart()
{
  return 2 + 4 * MAXTOUCH;
}

double FixContactHistory::memory_usage()
{
  return (double) atom->nmax * (sizeof(int) + MAXTOUCH * (sizeof(tagint) + 3 * sizeof(double)));
}
