/* granwave total-shear plugin (GPL-2.0, as LAMMPS): the shear rule both styles share.

   pair gran/hooke/total and fix wall/gran/total take the same "history" keyword for the
   Coulomb step: "total" (the default, the source paper's rule) caps the force,
   F_t = -sign(ds) min(k_t |ds|, mu |F_n|), and keeps the contact's total shear
   displacement ds; "rescaled" also rescales ds to the limit, as LAMMPS does.

   The Coulomb step itself is written in each style, not here: each follows its LAMMPS
   counterpart (gran/hooke/history; wall/gran's linear_history) operation for operation,
   and the two counterparts round differently (fn / fs against fscrit * (1 / fs), the
   rescaled ds with and without the tangential dashpot), so that where the rules agree
   the numbers are LAMMPS's to the last bit (tests/test_shear_history.py checks both). */

#ifndef GRANWAVE_TOTAL_SHEAR_H
#define GRANWAVE_TOTAL_SHEAR_H

#include "error.h"

#include <cstring>

namespace LAMMPS_NS {
namespace TotalShear {

//! The rescale flag of a "history" keyword's value (0: total, 1: rescaled); any other
//! word is an error of ``command`` (the style's command, named in the message).
inline int history_rescales(const char *command, const char *word, Error *error)
{
  if (strcmp(word, "total") == 0) return 0;
  if (strcmp(word, "rescaled") == 0) return 1;
  error->all(FLERR, "{}: history {} (use total or rescaled)", command, word);
}

}    // namespace TotalShear
}    // namespace LAMMPS_NS

#endif
