/* granwave total-shear plugin (GPL-2.0, as LAMMPS): fix wall/gran/total.

   fix ID group wall/gran/total k_n gamma_n k_t mu {xplane|yplane} lo hi
       [wiggle {x|y} A period] [history total|rescaled]

   A flat frictional wall with the disks' contact law, a_j = 0 and m_e = m_i: normal
   force k_n delta - gamma_n m_i v_n, history shear spring k_t capped at mu |F_n|, no
   tangential dashpot, torque a_i (n x F_t) as fix wall/gran's "granular hooke k_n gamma_n
   tangential linear_history k_t 0 mu damping mass_velocity" computes it, operation for
   operation. "history total" (the default) keeps the contact's total shear displacement
   when it slides; "history rescaled" rescales it to the Coulomb limit as wall/gran does.
   lo or hi may be NULL. wiggle moves a wall normal to it as A (1 - cos 2 pi t / period),
   t counted from the fix's definition, and gives every wall of the fix that velocity. */

#ifndef GRANWAVE_FIX_WALL_GRAN_TOTAL_H
#define GRANWAVE_FIX_WALL_GRAN_TOTAL_H

#include "fix.h"

namespace LAMMPS_NS {

class FixWallGranTotal : public Fix {
 public:
  FixWallGranTotal(class LAMMPS *, int, char **);
  ~FixWallGranTotal() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void reset_dt() override;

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
  double kn, gamman, kt, xmu;
  int axis;           // the walls' normal: 0 (xplane) or 1 (yplane)
  double lo, hi;
  int wiggle, waxis;
  double amplitude, wfreq;
  bigint time_origin;
  int rescale;
  double dt;
  double **shear;    // each atom's shear displacement against this wall
};

}    // namespace LAMMPS_NS

#endif
