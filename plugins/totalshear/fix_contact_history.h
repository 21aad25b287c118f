/* granwave total-shear plugin (GPL-2.0, as LAMMPS): the disk-disk contact histories.

   Each owned atom keeps a short list of the atoms it touches (by atom ID) and the shear
   displacement of each contact, seen from itself: the partner keeps the same contact with
   the opposite sign. Keyed by ID rather than by neighbour-list slot, the records follow
   the atoms through re-neighbouring, sorting, migration and restart files without the
   list-slot bookkeeping of LAMMPS's own history fix (whose header the wheel does not ship).
   Internal to pair gran/hooke/total, which creates it. */

#ifndef GRANWAVE_FIX_CONTACT_HISTORY_H
#define GRANWAVE_FIX_CONTACT_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixContactHistory : public Fix {
 public:
  //! The most contacts one disk may hold at once (a 2-D disk of radius a touches at most
  //! about pi / asin(a_min / (a + a_min)) others: 10 for the project's 3-sigma radii).
  static constexpr int MAXTOUCH = 16;

  FixContactHistory(class LAMMPS *, int, char **);
  ~FixContactHistory() override;
  int setmask() override { return 0; }

  //! Atom i's shear displacement of its contact with atom ID ``partner``, or nullptr.
  double *find(int i, tagint partner);
  //! As find(), creating a zero record when there is none (an error when i is full).
  double *find_or_add(int i, tagint partner);
  //! Forget atom i's contact with atom ID ``partner`` (nothing when it has none).
  void forget(int i, tagint partner);

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

 private:
  int *npartner;      // contacts held by each owned atom
  tagint **partner;   // their atom IDs
  double **shear;     // 3 displacement components per contact
};

}    // namespace LAMMPS_NS

#endif
