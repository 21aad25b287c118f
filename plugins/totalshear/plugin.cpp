/* granwave total-shear plugin (GPL-2.0, as LAMMPS): registers its three styles.

   Loaded with "plugin load <path>/totalshearplugin.so" (LAMMPS's PLUGIN package). The
   wheel ships no lammpsplugin.h, so the registration record is declared here as the
   LAMMPS manual ("Writing plugins") documents it: version, style, name, info, author, a
   creator (v1 for pair styles, v2 for fixes), and the DSO handle. */

#include "lammps.h"

#include "fix_contact_history.h"
#include "fix_wall_gran_total.h"
#include "pair_gran_hooke_total.h"

using namespace LAMMPS_NS;

extern "C" {
typedef void *(plugin_factory1)(void *);
typedef void *(plugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    plugin_factory1 *v1;
    plugin_factory2 *v2;
  } creator;
  void *handle;
} plugin_record;
typedef void (*plugin_register)(plugin_record *, void *);
}

static Pair *pair_creator(LAMMPS *lmp)
{
  return new PairGranHookeTotal(lmp);
}

static Fix *wall_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixWallGranTotal(lmp, narg, arg);
}

static Fix *history_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixContactHistory(lmp, narg, arg);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (plugin_register) regfunc;
  // compiled against this very wheel's headers (decks/plugin.py keys the build on it)
  const char *version = static_cast<LAMMPS *>(lmp)->version;
  const char *author = "granwave";
  plugin_record rec;

  rec = {version, "pair", "gran/hooke/total",
         "gran/hooke/history keeping the total shear displacement (granwave)", author, {}, handle};
  rec.creator.v1 = (plugin_factory1 *) &pair_creator;
  (*reg)(&rec, lmp);

  rec = {version, "fix", "wall/gran/total",
         "flat granular wall keeping the total shear displacement (granwave)", author, {}, handle};
  rec.creator.v2 = (plugin_factory2 *) &wall_creator;
  (*reg)(&rec, lmp);

  rec = {version, "fix", "GRANWAVE/CONTACT/HISTORY",
         "contact histories of pair gran/hooke/total (internal)", author, {}, handle};
  rec.creator.v2 = (plugin_factory2 *) &history_creator;
  (*reg)(&rec, lmp);
}
