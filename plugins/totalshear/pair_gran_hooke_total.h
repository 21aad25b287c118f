/* granwave total-shear plugin (GPL-2.0, as LAMMPS): pair style gran/hooke/total.

   pair_style gran/hooke/total k_n k_t gamma_n gamma_t mu dampflag [limit_damping]
                               [history total|rescaled]

   The arguments and the law of pair gran/hooke/history (Hookean normal spring, dashpot
   gamma_n scaled by the reduced mass, history shear spring k_t capped at mu |F_n|, with
   rotation), except when the Coulomb limit is reached: "history total" (the default)
   keeps the contact's total shear displacement, so F_t = -sign(ds) min(k_t |ds|, mu |F_n|)
   with ds accumulated over the whole contact (the source paper's rule); "history
   rescaled" rescales the stored displacement to the limit as gran/hooke/history does
   (kept to check that the two styles differ in that step only). No fix rigid, pour or
   deposit support; no single(). */

#ifndef GRANWAVE_PAIR_GRAN_HOOKE_TOTAL_H
#define GRANWAVE_PAIR_GRAN_HOOKE_TOTAL_H

#include "pair.h"

#include <string>

namespace LAMMPS_NS {

class PairGranHookeTotal : public Pair {
 public:
  PairGranHookeTotal(class LAMMPS *);
  ~PairGranHookeTotal() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void reset_dt() override;

 private:
  double kn, kt, gamman, gammat, xmu;
  int dampflag, limit_damping, rescale;
  double dt;
  int freeze_group_bit;
  double *maxrad;    // largest radius of each atom type
  class FixContactHistory *histories;
  std::string history_id;

  void allocate();
};

}    // namespace LAMMPS_NS

#endif
