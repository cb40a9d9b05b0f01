// SPDX-License-Identifier: GPL-2.0-or-later
// pair_style coldspray/tlsph [refupdate <strain>] [refmeasure gradient|stretch] [refbodies all|each]
//            [viscosity volumetric|pairwise] [hgplastic dissipative|capped|elastic]
//            [hgframe reference|current] [hgflow <f>] [vischeat yes|no] [frictionheat yes|no]
//            [supportgrowth <f>] [dmgpasses <n>] [cflvisc <f>]
// pair_coeff I I rho0 <v> E <v> nu <v> [cp <v>] [bv1 <v>] [bv2 <v>] [q1 <v>] [q2 <v>] [hg <v>] [hgv <v>]
//            [A B n C epdot0 m Ttrans Tmelt <v>...] [T0 <v>] [beta <v>]
//            [c0 <v> s <v> Gamma0 <v>] [d1 .. d5 <v>] [dcut <v>] [kappa <v>]
//
// Total-Lagrangian SPH (Ganzenmueller, Sauer, May, Hiermaier 2015; Bonet & Lok 1999 kernel
// correction). Bodies are the particles of one molecule ID; partners are body particles within
// the kernel support r_i + r_j in the reference configuration. The force is the exact
// counterpart of the discrete stress power V P:Fdot, so the stress work booked per particle
// balances the kinetic energy change. Stress: hypo-elastic Jaumann rate for the deviator with
// J2 radial return on a Johnson-Cook yield stress; pressure from the Us-Up EOS.

#include "pair_coldspray_tlsph.h"

#include "coldspray_state.h"
#include "coldspray_threads.h"
#include "fix_coldspray_integrate.h"
#include "material_models.h"
#include "small_tensor.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>

using namespace LAMMPS_NS;
using namespace coldspray;

static constexpr double BIG = std::numeric_limits<double>::max();
static constexpr double SHAPE_MIN_DET = 1.0e-10;    // |det A| below this: singular
static constexpr double SPARSE_MIN_DET = 0.02;    // ... or below this with few partners
static constexpr double HG_PLASTIC_STRAIN = 1.0e-3;    // pairs beyond it get viscous hourglass control
static constexpr double HG_DAMP_MAX = 0.5;    // largest dt x viscous hourglass rate (explicit damper limit)
// Explicit damper limit of the viscous hourglass control: the factor (<= 1) on a pair's damper
// that keeps dt x max(hgrate_i, hgrate_j) at most HG_DAMP_MAX (1 below it)
static inline double damper_limit(double dt, double hgrate_i, double hgrate_j)
{
  const double rate = dt * std::max(hgrate_i, hgrate_j);
  return (rate > HG_DAMP_MAX) ? HG_DAMP_MAX / rate : 1.0;
}
// fraction of the estimated stability limit of a particle's own strain operator that the step may
// take (constitutive_update). 1: the estimate is itself on the safe side; the two seed-2d edge
// particles that went unstable (1000 m/s, safety 0.4) sat at 1.7 and 1.8 times it while their
// oscillation grew (docs/numerics.md). 0.5 took 1.6 times the steps of 1 there, for the same
// energy balance.
static constexpr double OP_MARGIN = 1.0;
// values per partner entry in the threaded force pass (force_pass: pair_terms)
static constexpr int NPAIRBUF = 11;

// Hourglass error of a pair along its current vector: (T X - b) . x_ij. With T = F, b = x_ij it
// is the deviation of the pair from the smooth field; with T = Fdot, b = v_ij its rate.
static inline double error_along(const double *T, const double *X, const double *b, const double *xij)
{
  double TX[3];
  t_apply(T, X, TX);
  return (TX[0] - b[0]) * xij[0] + (TX[1] - b[1]) * xij[1] + (TX[2] - b[2]) * xij[2];
}

PairColdsprayTLSPH::PairColdsprayTLSPH(LAMMPS *lmp) :
    Pair(lmp), refupdate_strain(0.0), cfl_visc(1.2), update_pending(0), nmax(0), nmax_lcur(0), Fdef(nullptr), Mfor(nullptr),
    Bmat(nullptr), Fdot(nullptr), Lcur(nullptr), valid(nullptr), hgrate(nullptr), qmises(nullptr), hgstiff(nullptr), dtcfl(BIG), maxrad(0.0), dtstab(BIG), maxrad0(0.0), support_growth(1.0), comm_mode(0), fixint(nullptr),
    nupdates(0), partners_ncalls(-1), shape_dirty(true), hg_viscous(2), visc_pairwise(0), visc_heat(0),
    friction_heat(1), hg_current(0), hg_flow(0.0), hg_damage(0), hg_tangent(0), dmg_passes(0), ref_stretch(0), ref_per_body(0), maxmol(0), nthreads(1),
    gather_dirty(true), tcond(nullptr), nmax_cond(0), lost_total(0), lost_warned(0)
{
  single_enable = 0;
  restartinfo = 0;
  no_virial_fdotr_compute = 1;
  comm_forward = 42;    // F (9), P B^T (9), damage, valid, hgrate, Fdot (9), plastic strain, L (9), von Mises,
                        // sqrt(G_ep / G) (the last 11 only with hgframe current / hgflow / hgstiffness tangent:
                        // see pack_forward_comm)
}

PairColdsprayTLSPH::~PairColdsprayTLSPH()
{
  release_run_memory();  // the per-row work arrays (and the partner cache)
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

void PairColdsprayTLSPH::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "coldspray/tlsph:setflag");
  memory->create(cutsq, n + 1, n + 1, "coldspray/tlsph:cutsq");
  for (int i = 0; i <= n; i++)
    for (int j = 0; j <= n; j++) setflag[i][j] = 0;
  mat.assign(n + 1, Material());
}

void PairColdsprayTLSPH::settings(int narg, char **arg)
{
  // the value of keyword arg[k] as the index of its name in `names`; else an error naming
  // the keyword, the value and what is allowed
  auto choice = [&](int k, std::initializer_list<const char *> names, const char *allowed) {
    int index = 0;
    for (const char *name : names) {
      if (strcmp(arg[k + 1], name) == 0) return index;
      ++index;
    }
    error->all(FLERR, "pair_style coldspray/tlsph: {} {} is not allowed; allowed: {}", arg[k], arg[k + 1],
               allowed);
    return -1;
  };
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "refupdate") == 0 && iarg + 1 < narg) {
      refupdate_strain = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "hgplastic") == 0 && iarg + 1 < narg) {
      // `viscous` is the old name of `capped` (kept so that older decks run as they did)
      if (strcmp(arg[iarg + 1], "dissipative") == 0) hg_viscous = 2;
      else if (strcmp(arg[iarg + 1], "capped") == 0 || strcmp(arg[iarg + 1], "viscous") == 0) hg_viscous = 1;
      else if (strcmp(arg[iarg + 1], "elastic") == 0) hg_viscous = 0;
      else error->all(FLERR, "pair_style coldspray/tlsph: hgplastic {} is not allowed; allowed: dissipative "
                      "(default), capped (viscous), elastic", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "refmeasure") == 0 && iarg + 1 < narg) {
      ref_stretch = choice(iarg, {"gradient", "stretch"},
                           "gradient (max |F - I|, default), stretch (principal stretch of U)");
      iarg += 2;
    } else if (strcmp(arg[iarg], "refbodies") == 0 && iarg + 1 < narg) {
      ref_per_body = choice(iarg, {"all", "each"}, "all (default), each");
      iarg += 2;
    } else if (strcmp(arg[iarg], "hgframe") == 0 && iarg + 1 < narg) {
      hg_current = choice(iarg, {"reference", "current"}, "reference (default), current");
      iarg += 2;
    } else if (strcmp(arg[iarg], "hgflow") == 0 && iarg + 1 < narg) {
      hg_flow = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (hg_flow < 0.0) error->all(FLERR, "pair_style coldspray/tlsph: hgflow {} is not allowed; allowed: >= 0 "
                                    "(0 = off)", hg_flow);
      iarg += 2;
    } else if (strcmp(arg[iarg], "hgdamage") == 0 && iarg + 1 < narg) {
      hg_damage = choice(iarg, {"product", "max", "failed"}, "product (default), max, failed");
      iarg += 2;
    } else if (strcmp(arg[iarg], "hgstiffness") == 0 && iarg + 1 < narg) {
      hg_tangent = choice(iarg, {"elastic", "tangent"}, "elastic (default), tangent");
      iarg += 2;
    } else if (strcmp(arg[iarg], "viscosity") == 0 && iarg + 1 < narg) {
      visc_pairwise = choice(iarg, {"volumetric", "pairwise"}, "volumetric (default), pairwise");
      iarg += 2;
    } else if ((strcmp(arg[iarg], "vischeat") == 0 || strcmp(arg[iarg], "frictionheat") == 0) && iarg + 1 < narg) {
      const int flag = choice(iarg, {"no", "yes"}, "yes, no");
      if (arg[iarg][0] == 'v') visc_heat = flag;
      else friction_heat = flag;
      iarg += 2;
    } else if (strcmp(arg[iarg], "supportgrowth") == 0 && iarg + 1 < narg) {
      support_growth = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (support_growth < 1.0) error->all(FLERR, "pair_style coldspray/tlsph: supportgrowth must be >= 1, not {}", support_growth);
      iarg += 2;
    } else if (strcmp(arg[iarg], "dmgpasses") == 0 && iarg + 1 < narg) {
      dmg_passes = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (dmg_passes < 0 || dmg_passes > 100)
        error->all(FLERR, "pair_style coldspray/tlsph: dmgpasses must be 0-100 (0 = local damage), not {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "cflvisc") == 0 && iarg + 1 < narg) {
      cfl_visc = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else
      error->all(FLERR, "pair_style coldspray/tlsph: unknown keyword {} (or it lacks its value); accepted: "
                 "refupdate <strain>, refmeasure gradient|stretch, refbodies all|each, viscosity volumetric|pairwise, "
                 "hgplastic dissipative|capped|elastic, hgframe reference|current, hgflow <f>, "
                 "hgdamage product|max|failed, hgstiffness elastic|tangent, vischeat yes|no, frictionheat yes|no, supportgrowth <f>, "
                 "dmgpasses <n>, cflvisc <factor>", arg[iarg]);
  }
  if (refupdate_strain < 0.0) error->all(FLERR, "pair_style coldspray/tlsph: refupdate must be >= 0");
}

void PairColdsprayTLSPH::coeff(int narg, char **arg)
{
  if (narg < 3) error->all(FLERR, "pair_coeff I I coldspray/tlsph needs keyword/value pairs, e.g. "
                           "rho0 4430 E 114e9 nu 0.34");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  if ((narg - 2) % 2 != 0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: keywords come in `name value` pairs");

  Material M;
  bool haveA = false, haveEOS = false, haveD = false;
  for (int k = 2; k < narg; k += 2) {
    const std::string key = arg[k];
    const double v = utils::numeric(FLERR, arg[k + 1], false, lmp);
    if (key == "rho0") M.rho0 = v;
    else if (key == "E") M.E = v;
    else if (key == "nu") M.nu = v;
    else if (key == "cp") M.cp = v;
    else if (key == "q1") M.q1 = v;
    else if (key == "q2") M.q2 = v;
    else if (key == "hg") M.hg = v;
    else if (key == "hgv") M.hgv = v;
    else if (key == "bv1") M.bv1 = v;
    else if (key == "bv2") M.bv2 = v;
    else if (key == "A") { M.A = v; haveA = true; }
    else if (key == "B") M.B = v;
    else if (key == "n") M.n = v;
    else if (key == "C") M.C = v;
    else if (key == "epdot0") M.epdot0 = v;
    else if (key == "m") M.m = v;
    else if (key == "Ttrans") M.Ttrans = v;
    else if (key == "Tmelt") M.Tmelt = v;
    else if (key == "T0") M.T0 = v;
    else if (key == "beta") M.beta = v;
    else if (key == "c0") { M.c0 = v; haveEOS = true; }
    else if (key == "s") M.s = v;
    else if (key == "Gamma0") M.gamma0 = v;
    else if (key == "d1") { M.d1 = v; haveD = true; }
    else if (key == "d2") { M.d2 = v; haveD = true; }
    else if (key == "d3") { M.d3 = v; haveD = true; }
    else if (key == "d4") { M.d4 = v; haveD = true; }
    else if (key == "d5") { M.d5 = v; haveD = true; }
    else if (key == "dcut") M.dcut = v;
    else if (key == "kappa") M.kappa = v;
    else
      error->all(FLERR, "pair_coeff coldspray/tlsph: unknown keyword {} (see plugin/README.md)", key);
  }
  if (M.rho0 <= 0.0 || M.E <= 0.0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: rho0 and E must be given and positive");
  if (M.nu < 0.0 || M.nu >= 0.5) error->all(FLERR, "pair_coeff coldspray/tlsph: nu must be in [0,0.5)");
  const double nonneg[] = {M.bv1, M.bv2, M.hgv, M.hg, M.q1, M.q2};
  const char *nonneg_name[] = {"bv1", "bv2", "hgv", "hg", "q1", "q2"};
  for (int k = 0; k < 6; k++)
    if (nonneg[k] < 0.0)
      error->all(FLERR, "pair_coeff coldspray/tlsph: {} = {} is not allowed; allowed: >= 0", nonneg_name[k], nonneg[k]);
  M.jc = haveA ? 1 : 0;
  M.eos = haveEOS ? 1 : 0;
  M.dmg = haveD ? 1 : 0;
  if (M.jc && M.cp <= 0.0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: Johnson-Cook strength needs cp > 0 for the "
               "plastic heating");
  if (M.jc && M.epdot0 <= 0.0) error->all(FLERR, "pair_coeff coldspray/tlsph: epdot0 must be > 0");
  if (M.dmg && !M.jc)
    error->all(FLERR, "pair_coeff coldspray/tlsph: JC damage d1..d5 needs JC strength (A ...)");
  if (M.eos && M.c0 <= 0.0) error->all(FLERR, "pair_coeff coldspray/tlsph: c0 must be > 0");
  if (M.kappa < 0.0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: kappa = {} is not allowed; allowed: >= 0 [W/(m K)] (0 = adiabatic)",
               M.kappa);
  if (M.kappa > 0.0 && M.cp <= 0.0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: heat conduction (kappa > 0) needs cp > 0");
  if (M.T0 < 0.0) M.T0 = M.Ttrans;
  M.G = M.E / (2.0 * (1.0 + M.nu));
  M.K = M.E / (3.0 * (1.0 - 2.0 * M.nu));
  const double Kv = M.eos ? M.rho0 * M.c0 * M.c0 : M.K;
  M.cwave = sqrt((Kv + 4.0 * M.G / 3.0) / M.rho0);
  M.set = 1;

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      if (i != j) continue;    // cross-type partners use each particle's own material
      mat[i] = M;
      setflag[i][i] = 1;
      count++;
    }
  if (count == 0)
    error->all(FLERR, "pair_coeff coldspray/tlsph: give materials as `pair_coeff I I ...` (same type)");
}

void PairColdsprayTLSPH::init_style()
{
  if (force->newton_pair) error->all(FLERR, "pair_style coldspray/tlsph requires `newton off`");
  if (!atom->smd_flag) error->all(FLERR, "pair_style coldspray/tlsph requires `atom_style smd`");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "pair_style coldspray/tlsph requires `atom_modify map array`");
  if (!comm->ghost_velocity)
    error->all(FLERR, "pair_style coldspray/tlsph requires `comm_modify vel yes`");
  auto fixes = modify->get_fix_by_style("^coldspray/integrate");
  if (fixes.size() != 1)
    error->all(FLERR, "pair_style coldspray/tlsph requires exactly one `fix ID all coldspray/integrate` "
               "defined before the run");
  fixint = dynamic_cast<FixColdsprayIntegrate *>(fixes[0]);
  // a run resumed from a restart file: the reference-update state the fix read back
  double saved[3];
  if (fixint->take_pair_restart(saved)) {
    maxrad0 = saved[0];
    update_pending = saved[1] != 0.0;
    nupdates = (int) saved[2];
  }

  nthreads = thread_count(comm->nthreads);
  ref_periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  // type pairs this style acts on: init_one (called after init_style) marks them
  acts.assign((size_t) (atom->ntypes + 1) * (atom->ntypes + 1), 0);

  double rloc = 0.0;
  for (int i = 0; i < atom->nlocal; i++) rloc = std::max(rloc, atom->radius[i]);
  MPI_Allreduce(&rloc, &maxrad, 1, MPI_DOUBLE, MPI_MAX, world);
  if (maxrad <= 0.0)
    error->all(FLERR, "pair_style coldspray/tlsph: set the kernel support with `set ... diameter h`");
  if (maxrad0 == 0.0) maxrad0 = maxrad;
  // partners of a grown support are searched among the ghosts, which reach init_one's cutoff
  // (the grown support) + skin: no skin condition on the growth
  tagint mloc = 0;
  for (int i = 0; i < atom->nlocal; i++) mloc = std::max(mloc, atom->molecule[i]);
  MPI_Allreduce(&mloc, &maxmol, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  // one flag per body (molecule ID), only with refbodies each; resize keeps a pending update
  // across a second `run`
  if (ref_per_body) {
    if (maxmol > 10000000)
      error->all(FLERR, "pair_style coldspray/tlsph: refbodies each needs molecule IDs <= 1e7, largest is {}", maxmol);
    body_due.resize(maxmol + 1, 0);
  }
  partners_ncalls = -1;    // neighbour lists are rebuilt (and ncalls reset) after an init
  lost_total = 0;
  lost_warned = 0;
}

double PairColdsprayTLSPH::init_one(int i, int j)
{
  if (!mat[i].set || !mat[j].set)
    error->all(FLERR, "pair coldspray/tlsph: material of type {} or {} not set (pair_coeff I I ...)", i, j);
  acts[i * (atom->ntypes + 1) + j] = acts[j * (atom->ntypes + 1) + i] = 1;
  return 2.0 * std::max(maxrad, support_growth * maxrad0);
}

// sqrt(G_ep / G) of a particle that yielded in its last step (ST_EPDOT > 0), 1 otherwise:
// G_ep = G H / (3G + H) the elastic-plastic shear modulus of continued loading, H = d sigma_y /
// d ep the JC strain-hardening slope at the particle's rate and temperature (>= 0; a thermally
// softening particle is not given a negative stiffness). Rate hardening is left out: its tangent
// depends on the time step.
double PairColdsprayTLSPH::tangent_shear_ratio(const Material &M, const double *st) const
{
  if (!M.jc || st[ST_EPDOT] <= 0.0 || st[ST_DAMAGE] >= 1.0) return 1.0;
  const double ep = st[ST_EP];
  if (ep <= 0.0 || M.B <= 0.0) return 1.0;
  JCStrength jp{M.A, M.B, M.n, M.C, M.epdot0, M.m, M.Ttrans, M.Tmelt};
  const double ratio = (M.epdot0 > 0.0) ? st[ST_EPDOT] / M.epdot0 : 1.0;
  const double rate = (ratio > 1.0) ? 1.0 + M.C * std::log(ratio) : 1.0;
  const double H = std::max(0.0, M.B * M.n * std::pow(ep, M.n - 1.0) * rate * jc_thermal_factor(jp, st[ST_TEMP]));
  return sqrt(H / (3.0 * M.G + H));
}

// Damping constant c_ij [N s/m] of the viscous hourglass control of a pair (before the intact
// factor and the damper limit): alpha rho c V_i V_j W(R) / R, with pair means of alpha, rho, c.
// One definition for the force and for the rate bound hgrate, so the bound matches the force.
double PairColdsprayTLSPH::viscous_hg_coefficient(int i, int j, double w, double R2, bool capped) const
{
  const Material &Mi = mat[atom->type[i]], &Mj = mat[atom->type[j]];
  const double *vfrac = atom->vfrac, *rmass = atom->rmass;
  const double alpha = capped ? 0.5 * (Mi.hg + Mj.hg) : 0.5 * (Mi.hgv + Mj.hgv);
  const double rho = 0.5 * (rmass[i] / vfrac[i] + rmass[j] / vfrac[j]);
  const double c = 0.5 * (Mi.cwave + Mj.cwave);
  return alpha * rho * c * vfrac[i] * vfrac[j] * w / sqrt(R2);
}

void PairColdsprayTLSPH::grow_work()
{
  // Rows for this step's owned particles and ghosts (nothing indexes past them), with 1/16 to
  // spare for ghost counts that vary between rebuilds; not atom->nmax, which LAMMPS grows in
  // steps of 16384 (45 % more rows than particles at seed-3d's 8 per diameter). The count of
  // ghosts changes only where the neighbour lists are rebuilt, and so is the partner cache, so
  // a regrow never adds a shape rebuild.
  const int nall = atom->nlocal + atom->nghost;
  if (nall > nmax) {
    nmax = nall + nall / 16;
    memory->destroy(Fdef);
    memory->destroy(Mfor);
    memory->destroy(Bmat);
    memory->destroy(Fdot);
    memory->destroy(valid);
    memory->destroy(hgrate);
    memory->destroy(qmises);
    memory->destroy(hgstiff);
    memory->create(valid, nmax, "coldspray/tlsph:valid");
    memory->create(hgstiff, nmax, "coldspray/tlsph:hgstiff");
    memory->create(hgrate, nmax, "coldspray/tlsph:hgrate");
    memory->create(qmises, nmax, "coldspray/tlsph:qmises");
    memory->create(Fdef, nmax, 9, "coldspray/tlsph:F");
    memory->create(Mfor, nmax, 9, "coldspray/tlsph:M");
    memory->create(Bmat, nmax, 9, "coldspray/tlsph:B");
    memory->create(Fdot, nmax, 9, "coldspray/tlsph:Fdot");
    shape_dirty = true;    // B was held per local index
  }
  // L is read only with hgframe current (force pass, forward comm)
  const int lrows = hg_current ? nmax : 0;
  if (lrows != nmax_lcur) {
    memory->destroy(Lcur);
    if (lrows > 0) memory->create(Lcur, lrows, 9, "coldspray/tlsph:L");
    nmax_lcur = lrows;
  }
}

// Between runs the deck writes dumps, restart files and thermo checks: their buffers came on
// top of the cache (40 bytes an entry, 15 entries a particle in 3D) and the per-row arrays, the
// peak of the run (docs/benchmarks.md, "Memory"). The next run's set-up rebuilds both (compute:
// the cache at every set-up; B, the hourglass rate bounds and opwave with it; F, Fdot, M,
// valid, qmises and hgstiff are written in each force call before they are read), so they are
// freed here and allocated again there.
template <class T> static void release(std::vector<T> &v)
{
  std::vector<T>().swap(v);
}

void PairColdsprayTLSPH::release_run_memory()
{
  release(partners);
  release(pstart);
  release(rowlist);
  rows_nlocal = -1;
  partners_ncalls = -1;
  memory->destroy(Fdef);
  memory->destroy(Mfor);
  memory->destroy(Bmat);
  memory->destroy(Fdot);
  memory->destroy(Lcur);
  memory->destroy(valid);
  memory->destroy(hgrate);
  memory->destroy(qmises);
  memory->destroy(hgstiff);
  memory->destroy(tcond);
  nmax = nmax_lcur = nmax_cond = 0;
  release(opwave);
  release(shapeA);
  release(gown);
  release(gstart);
  release(gsplit);
  release(gentry);
  release(gowner);
  release(rblock);
  release(pblock);
  release(xlist);
  release(xown);
  release(xidx);
  release(xbefore);
  release(xafter);
  release(xbuf);
  shape_dirty = gather_dirty = true;
}

// minimum_image changes nothing unless its check says so (and takes a std::string each call);
// true if it moved X. Safe on threads (const on the domain, writes X only) once build_partners has
// taken the same X on one thread (see there)
bool PairColdsprayTLSPH::ref_minimum_image(double *X) const
{
  if (!domain->minimum_image_check(X[0], X[1], X[2])) return false;
  domain->minimum_image(FLERR, X);
  return true;
}

// Records the partner tags of the owned particles that have none yet (first set-up) and, with
// rerecord (a reference update), of those whose reference was reset: same molecule ID, a type
// pair this style acts on, within the kernel support r_i + r_j in the reference configuration
// (the current one there). Candidates come from a cell list over the owned and ghost particles
// (cells of the largest support + skin at the current positions), built here and freed on return:
// no neighbour list of the support is kept between these calls (issue 15 item 5). Each particle's
// tags are sorted, so they do not depend on the cell order, the atom order or the rank count.
void PairColdsprayTLSPH::record_partner_tags(bool rerecord)
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  tagint *tag = atom->tag, *molecule = atom->molecule;
  int *type = atom->type;
  double **x = atom->x;
  double *radius = atom->radius;
  std::vector<char> need(nlocal, 0);
  int nneed = 0;
  for (int i = 0; i < nlocal; i++) {
    const bool due = rerecord && (!ref_per_body || (molecule[i] >= 0 && molecule[i] <= maxmol && body_due[molecule[i]]));
    need[i] = fixint->partner_count(i) < 0 || due;
    nneed += need[i];
  }
  if (nneed == 0) return;
  const int ntypes = atom->ntypes;
  auto is_partner = [&](int i, int j) {
    if (molecule[i] != molecule[j] || !acts[type[i] * (ntypes + 1) + type[j]]) return false;
    double X[3];
    ref_vector(i, j, X);
    const double R2 = R2_of(X);
    const double h = radius[i] + radius[j];
    return !(R2 >= h * h || R2 <= 0.0);
  };
  // cells over the box of the particles in need, searched S cells out on each side: cells of half
  // the largest support + skin (5^3 of them around a particle) hold a third of the candidates that
  // 27 cells of the full width do
  constexpr int S = 2;
  double rmax = 0.0;
  for (int i = 0; i < nall; i++) rmax = std::max(rmax, radius[i]);
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (int i = 0; i < nlocal; i++)
    if (need[i])
      for (int d = 0; d < 3; d++) {
        lo[d] = std::min(lo[d], x[i][d]);
        hi[d] = std::max(hi[d], x[i][d]);
      }
  double cell = (2.0 * rmax + neighbor->skin) / S;
  for (;;) {
    double ncell = 1.0;
    bool one = true;  // the whole set in one cell a dimension: the grid is as small as it gets
    for (int d = 0; d < 3; d++) {
      const double span = std::floor((hi[d] - lo[d]) / cell);
      ncell *= span + 1.0 + 2 * S;
      one = one && span == 0.0;
    }
    // a sparse set (bodies far apart) gets bigger cells: at most about 4 cells a particle; a
    // rank with fewer than 16 particles never gets below the (1 + 2S)^3 cells, hence `one`
    if (ncell <= 4.0 * (nall + 16) || one) break;
    cell *= 1.25;
  }
  int nc[3];
  for (int d = 0; d < 3; d++) {
    lo[d] -= S * cell;
    nc[d] = (int) std::floor((hi[d] - lo[d]) / cell) + 1 + S;
  }
  auto cell_of = [&](const double *xi, int *c) {
    for (int d = 0; d < 3; d++) {
      const double u = std::floor((xi[d] - lo[d]) / cell);
      if (!(u >= 0.0 && u < nc[d])) return false;
      c[d] = (int) u;
    }
    return true;
  };
  const size_t ncells = (size_t) nc[0] * nc[1] * nc[2];
  std::vector<int> cstart(ncells + 1, 0), cid(nall, -1);
  for (int j = 0; j < nall; j++) {
    int c[3];
    if (cell_of(x[j], c)) cstart[(cid[j] = (c[2] * nc[1] + c[1]) * nc[0] + c[0]) + 1]++;
  }
  for (size_t c = 0; c < ncells; c++) cstart[c + 1] += cstart[c];
  std::vector<int> members(cstart[ncells]);
  {
    std::vector<int> next(cstart.begin(), cstart.end() - 1);
    for (int j = 0; j < nall; j++)
      if (cid[j] >= 0) members[next[cid[j]]++] = j;
  }
  std::vector<int>().swap(cid);
  std::vector<tagint> found;
  for (int i = 0; i < nlocal; i++) {
    if (!need[i]) continue;
    int c[3];
    cell_of(x[i], c);
    found.clear();
    for (int dz = -S; dz <= S; dz++)
      for (int dy = -S; dy <= S; dy++)
        for (int dx = -S; dx <= S; dx++) {
          const int cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
          if (cx < 0 || cy < 0 || cz < 0 || cx >= nc[0] || cy >= nc[1] || cz >= nc[2]) continue;
          const size_t k = ((size_t) cz * nc[1] + cy) * nc[0] + cx;
          for (int m = cstart[k]; m < cstart[k + 1]; m++)
            if (is_partner(i, members[m])) found.push_back(tag[members[m]]);
        }
    std::sort(found.begin(), found.end());
    // a partner met twice (two images of a ghost) is one partner
    const int n = (int) (std::unique(found.begin(), found.end()) - found.begin());
    fixint->set_partner_tags(i, found.data(), n);
  }
}

// The rows of the partner cache: the owned particles of a type this style acts on, ascending
// (the rows a half neighbour list of this style had)
void PairColdsprayTLSPH::set_rows()
{
  const int nlocal = atom->nlocal, ntypes = atom->ntypes;
  int *type = atom->type;
  std::vector<char> any(ntypes + 1, 0);
  for (int t = 1; t <= ntypes; t++)
    for (int u = 1; u <= ntypes; u++) any[t] = any[t] || acts[t * (ntypes + 1) + u];
  rowlist.clear();
  for (int i = 0; i < nlocal; i++)
    if (any[type[i]]) rowlist.push_back(i);
  rows_nlocal = nlocal;
}

// Cache the body partners of every owned particle of a row from its partner tags: the local
// index of each partner (atom->map, the image closest to i), X = x0_j - x0_i, the kernel value
// and gradient. Valid until the next neighbour-list build (local and ghost indices are stable in
// between) or reference update. Each pair of two owned particles is entered once, in the row of
// the lower local index (as the half neighbour list did); a pair with a ghost in the owned
// particle's row (its rank computes that end). A partner absent from this rank, not even a
// ghost, is counted (fix coldspray/integrate vector 4 and 5) and warned about. The entries of each
// row are counted first and the cache allocated at that size.
void PairColdsprayTLSPH::build_partners(bool rerecord)
{
  set_rows();
  ref_wrap = ref_periodic;
  record_partner_tags(rerecord);
  const int inum = (int) rowlist.size();
  int *ilist = rowlist.data();
  double *radius = atom->radius;
  tagint *molecule = atom->molecule;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;

  // partner j of i: same body, 0 < |X| < r_i + r_j (the recorded tags are; kept as a guard); P.j and X set
  bool wrapped = false;    // some entry's X is a minimum image (written with one block only: periodic)
  auto partner = [&](int i, int j, Partner &P, double *X) {
    if (molecule[i] != molecule[j]) return false;
    P.j = j;
    if (ref_vector(i, j, X)) wrapped = true;
    const double R2 = R2_of(X);
    const double h = radius[i] + radius[j];
    return !(R2 >= h * h || R2 <= 0.0);
  };
  // count (fill = false: pstart[ii + 1] = partners of row ii; lost: tags not on this rank) or
  // fill rows [lo, hi)
  auto rows = [&](int lo, int hi, bool fill, bigint &lost) {
    for (int ii = lo; ii < hi; ii++) {
      const int i = ilist[ii];
      const tagint np = std::max(fixint->partner_count(i), (tagint) 0);
      const tagint *tags = fixint->partner_tags(i);
      int n = 0;
      Partner *out = fill ? partners.data() + pstart[ii] : nullptr;
      for (tagint k = 0; k < np; k++) {
        // a tag beyond the largest one (its atom lost) is not in the map
        int j = tags[k] <= atom->map_tag_max ? atom->map(tags[k]) : -1;
        if (j < 0) {
          lost++;
          continue;
        }
        j = domain->closest_image(i, j);
        if (j < nlocal && j < i) continue;    // entered in j's row
        Partner P;
        double X[3];
        if (!partner(i, j, P, X)) continue;
        if (fill) {
          double R2, w, dw;
          kernel_of(X, radius[i] + radius[P.j], dim, R2, w, dw);
          const double R = sqrt(R2);
          for (int c = 0; c < 3; c++) P.g[c] = dw * X[c] / R;
          P.w = w;
          out[n] = P;
        }
        n++;
      }
      if (!fill) pstart[ii + 1] = n;
    }
  };
  pstart.assign(inum + 1, 0);
  // One block of consecutive rows per thread; one block in a periodic box. Domain::minimum_image
  // (the pinned LAMMPS) is const and writes only its argument, so the passes call it on threads;
  // but it stops the run (error->one, an exception) for a distance of many box lengths (16 in its
  // source), and an exception must not leave an OpenMP region (std::terminate). Here, on one thread,
  // that is met first: the passes take the same X from the same x0 (a reference update rebuilds the
  // cache). One block also keeps `wrapped` written by one thread.
  const int nb = (nthreads > 1 && !periodic) ? nthreads : 1;
  std::vector<bigint> lost_in(nb, 0);    // per block, counted in the count pass
  auto blocks = [&](bool fill) {
#pragma omp parallel for num_threads(nb) schedule(static, 1)
    for (int b = 0; b < nb; b++) {
      bigint lost = 0;
      rows((int) ((long) inum * b / nb), (int) ((long) inum * (b + 1) / nb), fill, lost);
      if (!fill) lost_in[b] = lost;
    }
  };
  blocks(false);
  for (int ii = 0; ii < inum; ii++) pstart[ii + 1] += pstart[ii];
  // The cache keeps its memory when the new count fills it to within 1/8 (most rebuilds: no new
  // pages); otherwise it is freed before the new one is allocated at its exact size (both at
  // once would double the peak) and so also gives back memory when the count fell.
  const size_t nent = pstart[inum];
  if (nent > partners.capacity() || nent < partners.capacity() - partners.capacity() / 8)
    std::vector<Partner>().swap(partners);
  partners.resize(nent);
  blocks(true);
  ref_wrap = wrapped;
  bigint lost = 0, lost_all = 0;
  for (bigint v : lost_in) lost += v;
  MPI_Allreduce(&lost, &lost_all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  lost_total += lost_all;
  fixint->count_lost_partners(lost_all, lost_total);
  if (lost_all > 0 && !lost_warned && comm->me == 0) {
    error->warning(FLERR, "pair coldspray/tlsph: {} partner entries are not on their particle's rank, not even as "
                   "ghosts, at step {}: those pairs act on one end only or not at all (counted in fix "
                   "coldspray/integrate vector 4 and 5; raise `comm_modify cutoff`)", lost_all, update->ntimestep);
    lost_warned = 1;
  }
  partners_ncalls = neighbor->ncalls;
  shape_dirty = true;
  gather_dirty = true;
  partner_builds += 1.0;
}

// Gather lists of the threaded passes: each owned particle's list row, and the entries of other
// rows that name it as partner j, ascending (a counting sort over the entries, visited in
// ascending order), with their owners; the blocks of rows and their cross entries.
void PairColdsprayTLSPH::build_gather()
{
  const int inum = (int) rowlist.size();
  int *ilist = rowlist.data();
  const int nlocal = atom->nlocal;
  const int nent = (int) partners.size();
  gown.assign(nlocal, -1);
  for (int ii = 0; ii < inum; ii++) gown[ilist[ii]] = ii;
  gstart.assign(nlocal + 1, 0);
  for (int kp = 0; kp < nent; kp++)
    if (partners[kp].j < nlocal) gstart[partners[kp].j + 1]++;
  for (int i = 0; i < nlocal; i++) gstart[i + 1] += gstart[i];
  gentry.resize(gstart[nlocal]);
  gowner.resize(gstart[nlocal]);
  std::vector<int> next(gstart.begin(), gstart.end() - 1);
  for (int ii = 0; ii < inum; ii++)
    for (int kp = pstart[ii]; kp < pstart[ii + 1]; kp++) {
      const Partner &P = partners[kp];
      if (P.j >= nlocal) continue;
      const int g = next[P.j]++;
      gentry[g] = kp;
      gowner[g] = ilist[ii];
    }
  gsplit.resize(nlocal);
  for (int i = 0; i < nlocal; i++) {
    int s = gstart[i];
    if (gown[i] < 0) s = gstart[i + 1];
    else
      while (s < gstart[i + 1] && gentry[s] < pstart[gown[i]]) s++;
    gsplit[i] = s;
  }

  // Blocks: consecutive rows with about as much work each. A row's work is its particle's
  // partner count, the entries of its row plus those naming it (each entry adds to both
  // particles, and the partner's half lands in the partner's block), plus BLOCK_ROW_WORK for the
  // per-particle work (zeroing the sums, F and L from them). Rows later in the list (higher up in
  // LAMMPS' spatial sort: the powder, with free surfaces) have fewer entries of their own per
  // partner, so splitting by a row's own entries gave the second block 7 % more work in the force
  // pass and 12 % in the deformation pass (seed-3d, thread CPU times per block, measured).
  static constexpr long BLOCK_ROW_WORK = 2;
  const int nb = std::max(1, nthreads);
  std::vector<long> wsum(inum + 1, 0);
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const long side = (i < nlocal) ? gstart[i + 1] - gstart[i] : 0;
    wsum[ii + 1] = wsum[ii] + (pstart[ii + 1] - pstart[ii]) + side + BLOCK_ROW_WORK;
  }
  rblock.assign(nb + 1, inum);
  rblock[0] = 0;
  for (int b = 1; b < nb; b++)
    rblock[b] = (int) (std::lower_bound(wsum.begin(), wsum.begin() + inum, wsum[inum] * b / nb) - wsum.begin());
  pblock.assign(nlocal, -1);
  for (int b = 0; b < nb; b++)
    for (int ii = rblock[b]; ii < rblock[b + 1]; ii++) pblock[ilist[ii]] = b;
  xlist.clear();
  xown.clear();
  xidx.assign(nent, -1);
  for (int b = 0; b < nb; b++)
    for (int ii = rblock[b]; ii < rblock[b + 1]; ii++)
      for (int kp = pstart[ii]; kp < pstart[ii + 1]; kp++) {
        const int j = partners[kp].j;
        if (j < nlocal && pblock[j] != b) {
          xidx[kp] = (int) xlist.size();
          xlist.push_back(kp);
          xown.push_back(ilist[ii]);
        }
      }
  xbefore.resize(nlocal);
  xafter.resize(nlocal);
  for (int i = 0; i < nlocal; i++) {
    int s = gstart[i], e = gstart[i + 1];
    if (pblock[i] >= 0) {
      const int first = pstart[rblock[pblock[i]]], last = pstart[rblock[pblock[i] + 1]];
      while (s < gstart[i + 1] && gentry[s] < first) s++;
      e = s;
      while (e < gstart[i + 1] && gentry[e] < last) e++;
    } else
      s = e;    // no row, no block: every entry naming i is cross, all taken after
    xbefore[i] = s;
    xafter[i] = e;
  }
  gather_dirty = false;
}

// Partner sums: shape matrix A_i = sum V_j X_ij (x) gradW, and the uncorrected F and Fdot.
// With a half list every partner pair is met once; j's sums take the same outer products.
void PairColdsprayTLSPH::deformation_pass(double **state)
{
  const int inum = (int) rowlist.size();
  int *ilist = rowlist.data();
  double **x = atom->x, **vest = atom->v;
  double *vfrac = atom->vfrac;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;

  // The shape matrix A_i and its inverse B_i depend only on reference data (X, V0), so they
  // are computed when the partner cache is (re)built and kept until the next build.
  // The sums of F and Fdot of an owned particle are taken in its rows of Fdef and Fdot, which
  // finish() then turns into F and Fdot (no step reads the old ones in between).
  const bool shape = shape_dirty;
  const bool threaded = nthreads > 1;
  if (threaded) {
    // zeroed per particle by the gather below
    if (shape) shapeA.resize(9 * (size_t) nlocal);
    if (gather_dirty) build_gather();
  } else {
    if (shape) shapeA.assign(9 * (size_t) nlocal, 0.0);
    if (nlocal > 0) {
      std::fill(Fdef[0], Fdef[0] + 9 * (size_t) nlocal, 0.0);
      std::fill(Fdot[0], Fdot[0] + 9 * (size_t) nlocal, 0.0);
    }
  }
  double *A = shapeA.data();

  // What entry k of owner i adds: V_j X_ij (x) g to A_i (only when the shape is rebuilt), and the
  // same outer products of x_ij and v_ij to the sums of F_i and Fdot_i; to_j: also V_i times them
  // to partner j's sums (j owned). One definition for every loop below, so each term has the same
  // bits whichever thread or loop adds it.
  auto entry = [&](int i, int k, bool to_i, bool to_j) {
    const Partner &P = partners[k];
    const int j = P.j;
    if (shape) {
      double X[3];
      ref_vector(i, j, X);
      if (to_i) t_add_outer(&A[9 * i], vfrac[j], X, P.g);
      if (to_j) t_add_outer(&A[9 * j], vfrac[i], X, P.g);
    }
    const double xij[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
    const double vij[3] = {vest[j][0] - vest[i][0], vest[j][1] - vest[i][1], vest[j][2] - vest[i][2]};
    if (to_i) {
      t_add_outer(Fdef[i], vfrac[j], xij, P.g);
      t_add_outer(Fdot[i], vfrac[j], vij, P.g);
    }
    if (to_j) {
      t_add_outer(Fdef[j], vfrac[i], xij, P.g);
      t_add_outer(Fdot[j], vfrac[i], vij, P.g);
    }
  };
  // F = (sum) B and Fdot = (sum) B of particle i once its sums (in Fdef[i], Fdot[i]) are
  // complete; L = Fdot F^-1 (only with hgframe current: nothing else reads it)
  auto finish = [&](int i) {
    valid[i] = 0.0;
    if (state[i][ST_NPART] == 0) {
      t_identity(Fdef[i]);
      t_zero(Fdot[i]);
    } else {
      double Fs[9], Fds[9];
      for (int k = 0; k < 9; k++) {
        Fs[k] = Fdef[i][k];
        Fds[k] = Fdot[i][k];
      }
      t_mul(Fs, Bmat[i], Fdef[i]);
      t_mul(Fds, Bmat[i], Fdot[i]);
      if (dim == 2) {
        Fdef[i][2] = Fdef[i][5] = Fdef[i][6] = Fdef[i][7] = 0.0;
        Fdef[i][8] = 1.0;
        Fdot[i][2] = Fdot[i][5] = Fdot[i][6] = Fdot[i][7] = Fdot[i][8] = 0.0;
      }
      // a collapsed or inverted F (det < 1e-3) also makes the particle detached for this step
      double Finv[9];
      if (t_det(Fdef[i]) >= 1.0e-3 && t_inverse(Fdef[i], Finv, 1.0e-14)) {
        valid[i] = 1.0;
        if (hg_current) t_mul(Fdot[i], Finv, Lcur[i]);
      } else {
        t_identity(Fdef[i]);
        t_zero(Fdot[i]);
      }
    }
    if (hg_current && valid[i] == 0.0) t_zero(Lcur[i]);
  };
  if (threaded) {
    // the blocks of the force pass (rblock, xlist in the header): each block on one thread adds
    // the cross entries of earlier blocks to its particles, scatters its rows as the one-thread
    // loop below does (a cross entry to its owner only), then adds the cross entries of later
    // blocks: every sum in entry order, bit-identical to one thread
    auto zero = [&](int i) {
      if (shape) t_zero(&A[9 * i]);
      t_zero(Fdef[i]);
      t_zero(Fdot[i]);
    };
    // side entry g of particle i (its owner's row in another block): the partner's half only
    auto side = [&](int g) { entry(gowner[g], gentry[g], false, true); };
    const int nb = (int) rblock.size() - 1;
#pragma omp parallel num_threads(nthreads)
    {
#pragma omp for schedule(static, 1)
      for (int blk = 0; blk < nb; blk++) {
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          zero(i);
          for (int g = gstart[i]; g < xbefore[i]; g++) side(g);
        }
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          for (int k = pstart[ii]; k < pstart[ii + 1]; k++) entry(i, k, true, partners[k].j < nlocal && xidx[k] < 0);
        }
        // the block's sums are complete (no other thread adds to its particles): without a
        // shape rebuild, F and Fdot follow at once, while the sums are in cache
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          for (int g = xafter[i]; g < gstart[i + 1]; g++) side(g);
          if (!shape) finish(i);
        }
      }
      // owned particles without a row: only cross entries
#pragma omp for schedule(static)
      for (int i = 0; i < nlocal; i++)
        if (pblock[i] < 0) {
          zero(i);
          for (int g = gstart[i]; g < gstart[i + 1]; g++) side(g);
          if (!shape) finish(i);
        }
    }
  } else
    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      for (int k = pstart[ii]; k < pstart[ii + 1]; k++) entry(i, k, true, partners[k].j < nlocal);
    }

  if (shape) {
    // partner count, and the rate sum_j c_ij / m_i [1/s] at which the viscous hourglass control
    // would damp a particle if all its pairs were plastic (c_ij of force_pass with intact = 1;
    // alpha = hg for `capped`, hgv for `dissipative`)
    const bool hg_rate_capped = hg_viscous != 2;
    std::vector<int> np(nlocal, 0);
    // sum_j V_j g_ij of each particle (before B; the kernel gradient of partner j seen from i is
    // -g of the entry in j's row), for the self term of opwave
    std::vector<double> gsum(3 * (size_t) nlocal, 0.0);
    double *rmass = atom->rmass;
    if (threaded) {
#pragma omp parallel for num_threads(nthreads) schedule(static)
      for (int i = 0; i < nlocal; i++) {
        hgrate[i] = 0.0;
        double *gs = &gsum[3 * (size_t) i];
        in_entry_order(
            i,
            [&](int kp) {
              np[i]++;
              const Partner &P = partners[kp];
              double X[3];
              ref_vector(i, P.j, X);
              hgrate[i] += viscous_hg_coefficient(i, P.j, P.w, R2_of(X), hg_rate_capped) / rmass[i];
              for (int c = 0; c < 3; c++) gs[c] += vfrac[P.j] * P.g[c];
            },
            [&](int g) {
              np[i]++;
              const Partner &P = partners[gentry[g]];
              double X[3];
              ref_vector(gowner[g], i, X);
              hgrate[i] += viscous_hg_coefficient(gowner[g], i, P.w, R2_of(X), hg_rate_capped) / rmass[i];
              for (int c = 0; c < 3; c++) gs[c] -= vfrac[gowner[g]] * P.g[c];
            });
      }
    } else {
      for (int i = 0; i < nlocal; i++) hgrate[i] = 0.0;
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        for (int k = pstart[ii]; k < pstart[ii + 1]; k++) {
          const Partner &P = partners[k];
          const int j = P.j;
          double X[3];
          ref_vector(i, j, X);
          const double cij = viscous_hg_coefficient(i, j, P.w, R2_of(X), hg_rate_capped);
          np[i]++;
          hgrate[i] += cij / rmass[i];
          for (int c = 0; c < 3; c++) gsum[3 * (size_t) i + c] += vfrac[j] * P.g[c];
          if (j < nlocal) {
            np[j]++;
            hgrate[j] += cij / rmass[j];
            for (int c = 0; c < 3; c++) gsum[3 * (size_t) j + c] -= vfrac[i] * P.g[c];
          }
        }
      }
    }
#pragma omp parallel for num_threads(nthreads) schedule(static)
    for (int i = 0; i < nlocal; i++) {
      double *a = &A[9 * i];
      if (dim == 2) {
        a[2] = a[5] = a[6] = a[7] = 0.0;
        a[8] = 1.0;
      }
      // Detached particle (no stress, no hourglass force): a singular shape matrix, or a nearly
      // singular one (|det A| < 0.02; ~1 inside a body, ~2^-dim at a corner) built from few
      // partners (< 4 dim; 12 inside a 2D body, 32 in 3D): a jetted fragment or a torn edge, whose
      // B is large and noisy. Such particles blew up the 2D seed at 900-1100 m/s (15 and 20
      // particles per diameter, measured). A well-populated but ill-conditioned A is kept: in a
      // strongly compressed reference configuration |det A| fell to 0.006 with 12 partners, and
      // the correction there is exact (the reference-update test).
      const bool sparse = np[i] < 6 * dim && std::fabs(t_det(a)) < SPARSE_MIN_DET;
      if (!(np[i] > 0 && !sparse && t_inverse(a, Bmat[i], SHAPE_MIN_DET))) {
        t_identity(Bmat[i]);
        np[i] = 0;
      }
      state[i][ST_NPART] = np[i];
    }

    // opwave (header): how much F_i changes when one particle of its support moves by a unit
    // displacement, |B_i^T g| V_j for partner j and |B_i^T sum_j V_j g_ij| for i itself. It sets the
    // frequency of the stiffest mode the particle's own stress can drive (constitutive_update).
    // A maximum is exact in any order; the sum gsum was taken in entry order.
    auto btg = [&](int i, const double *g) {
      const double *Bm = Bmat[i];
      double u2 = 0.0;
      for (int b = 0; b < 3; b++) {
        const double u = Bm[b] * g[0] + Bm[3 + b] * g[1] + Bm[6 + b] * g[2];
        u2 += u * u;
      }
      return sqrt(u2);
    };
    opwave.assign(nlocal, 0.0);
    if (threaded) {
#pragma omp parallel for num_threads(nthreads) schedule(static)
      for (int i = 0; i < nlocal; i++) {
        double m = 0.0;
        in_entry_order(
            i, [&](int kp) { m = std::max(m, vfrac[partners[kp].j] * btg(i, partners[kp].g)); },
            [&](int g) { m = std::max(m, vfrac[gowner[g]] * btg(i, partners[gentry[g]].g)); });
        opwave[i] = m;
      }
    } else {
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        for (int k = pstart[ii]; k < pstart[ii + 1]; k++) {
          const Partner &P = partners[k];
          opwave[i] = std::max(opwave[i], vfrac[P.j] * btg(i, P.g));
          if (P.j < nlocal) opwave[P.j] = std::max(opwave[P.j], vfrac[i] * btg(P.j, P.g));
        }
      }
    }
#pragma omp parallel for num_threads(nthreads) schedule(static)
    for (int i = 0; i < nlocal; i++)
      opwave[i] = (state[i][ST_NPART] > 0) ? opwave[i] + btg(i, &gsum[3 * (size_t) i]) : 0.0;
    shape_dirty = false;
    // A is scratch of the rebuild (B is kept): its 9 doubles per particle go back until the next
    std::vector<double>().swap(shapeA);
  }

  if (!(threaded && !shape)) {
#pragma omp parallel for num_threads(nthreads) schedule(static)
    for (int i = 0; i < nlocal; i++) finish(i);
  }
}

// New reference = current configuration. Volumes become current volumes; stress (Cauchy),
// plastic strain, damage, heat and energies are kept, so only F restarts from identity.
void PairColdsprayTLSPH::reference_update(double **)
{
  double **x = atom->x, **x0 = atom->x0;
  double *vfrac = atom->vfrac;
  const int nall = atom->nlocal + atom->nghost;
  double *radius = atom->radius;
  const double rcap = support_growth * maxrad0;
  tagint *molecule = atom->molecule;
  // per particle, writes its own row only
#pragma omp parallel for num_threads(nthreads) schedule(static)
  for (int i = 0; i < nall; i++) {
    if (ref_per_body && (molecule[i] < 0 || molecule[i] > maxmol || !body_due[molecule[i]])) continue;
    const double J = t_det(Fdef[i]);
    if (J > 1.0e-3) {
      vfrac[i] *= J;
      if (support_growth > 1.0) radius[i] = std::min(rcap, radius[i] * std::max(1.0, t_max_stretch(Fdef[i])));
    }
    x0[i][0] = x[i][0];
    x0[i][1] = x[i][1];
    x0[i][2] = x[i][2];
  }
}

// tr D = tr(Fdot F^-1), the volumetric strain rate [1/s]
static inline double st_trD(const double *Fd, const double *Finv)
{
  double L[9];
  t_mul(Fd, Finv, L);
  return L[0] + L[4] + L[8];
}

// The half of this step's stress work that the stress of the previous force call (t(n)) does:
// dt/2 V(n) sigma(n) : D(n) [J], with D(n) = sym(Fdot F(n)^-1), V(n) = V0 det F(n) and
// F(n) = F(n+1) - dt Fdot (the positions of t(n) are x(n+1) - dt v(n+1/2), and F is linear in
// them); ws the part of the deviatoric stress and pressure, wq that of the bulk viscosity's q.
// Uses F, Fdot and V0 of the reference in force now; a degenerate F(n) falls back to F(n+1).
void PairColdsprayTLSPH::previous_half_work(double **state, int i, double &ws, double &wq) const
{
  ws = wq = 0.0;
  const double *F = Fdef[i], *Fd = Fdot[i];
  const double dt = update->dt;
  double Fn[9], Fninv[9], L[9], Dn[9];
  for (int k = 0; k < 9; k++) Fn[k] = F[k] - dt * Fd[k];
  double Jn = t_det(Fn);
  if (Jn < 1.0e-3 || !t_inverse(Fn, Fninv, 1.0e-14)) {
    Jn = t_det(F);
    if (Jn < 1.0e-3 || !t_inverse(F, Fninv, 1.0e-14)) return;
  }
  t_mul(Fd, Fninv, L);
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) Dn[3 * a + b] = 0.5 * (L[3 * a + b] + L[3 * b + a]);
  const double *st = state[i];
  double s_old[9];
  sym_from6(&st[S_XX], s_old);
  const double trDn = Dn[0] + Dn[4] + Dn[8];
  const double hV = 0.5 * dt * atom->vfrac[i] * Jn;
  ws = hV * (t_ddot(s_old, Dn) - st[ST_PRESS] * trDn);
  wq = hV * st[ST_QV] * (-trDn);
}

// Elastic energy a particle gives up when it fails (D = 1) [J]: the deviatoric part V s:s/(4G),
// and the volumetric part V p^2/(2K) of a tension, which the failed state (pressure in compression
// only) cannot hold; K = rho0 c0^2 with the EOS, as for ALLSE.
static double failure_release(const PairColdsprayTLSPH::Material &M, double V, const double *s, double p)
{
  double e = V * t_ddot(s, s) / (4.0 * M.G);
  if (p < 0.0) e += V * p * p / (2.0 * (M.eos ? M.rho0 * M.c0 * M.c0 : M.K));
  return e;
}

void PairColdsprayTLSPH::constitutive_update(double **state, bool advance)
{
  const int dim = domain->dimension;
  double **vest = atom->v;
  double *vfrac = atom->vfrac, *rmass = atom->rmass, *radius = atom->radius;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  double dtlow = BIG, dtstablow = BIG;

  if (dmg_passes > 0) domega.assign((size_t) nlocal + atom->nghost, 0.0);

  // per particle, each thread its own; dynamic: plastic particles (JC return map) cost more and
  // sit together in the impact zone
#pragma omp parallel for num_threads(nthreads) schedule(dynamic, 256) reduction(min : dtlow, dtstablow)
  for (int i = 0; i < nlocal; i++) {
    const Material &M = mat[type[i]];
    double *st = state[i];
    if (st[ST_TEMP] < 0.0) st[ST_TEMP] = M.T0;
    if (!M.set) {
      t_zero(Mfor[i]);
      qmises[i] = 0.0;
      hgstiff[i] = 1.0;
      continue;
    }
    const double *F = Fdef[i];
    double detF = t_det(F);
    double Finv[9];
    const bool isolated = valid[i] == 0.0 || !t_inverse(F, Finv, 1.0e-14);
    if (isolated) {
      t_zero(Mfor[i]);
      qmises[i] = 0.0;
      hgstiff[i] = 1.0;
      continue;
    }
    const double Vcur = vfrac[i] * detF;
    const double Jtot = Vcur * M.rho0 / rmass[i];
    // initial particle spacing V0^(1/dim) of the bulk viscosity, once per particle
    const double Lc = visc_pairwise ? 0.0 : (dim == 3 ? cbrt(rmass[i] / M.rho0) : sqrt(rmass[i] / M.rho0));
    st[ST_JAC] = Jtot;

    double s_old[9], s_new[9], qv = 0.0;
    sym_from6(&st[S_XX], s_old);
    double p_old = st[ST_PRESS], p = p_old;

    if (advance) {
      double L[9], D[9], W[9];
      t_mul(Fdot[i], Finv, L);
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          D[3 * a + b] = 0.5 * (L[3 * a + b] + L[3 * b + a]);
          W[3 * a + b] = 0.5 * (L[3 * a + b] - L[3 * b + a]);
        }
      const double trD = D[0] + D[4] + D[8];
      double WS[9], SW[9];
      t_mul(W, s_old, WS);
      t_mul(s_old, W, SW);
      double s_tr[9];
      for (int k = 0; k < 9; k++) {
        const double dd = D[k] - ((k % 4 == 0) ? trD / 3.0 : 0.0);
        s_tr[k] = s_old[k] + dt * (2.0 * M.G * dd + WS[k] - SW[k]);
      }
      double dep = 0.0, sy = 0.0;
      const bool failed = st[ST_DAMAGE] >= 1.0;
      if (failed) {
        t_zero(s_new);
      } else if (M.jc) {
        const double q_tr = sqrt(1.5 * t_ddot(s_tr, s_tr));
        JCStrength jp{M.A, M.B, M.n, M.C, M.epdot0, M.m, M.Ttrans, M.Tmelt};
        dep = jc_return_map(jp, q_tr, M.G, st[ST_EP], dt, st[ST_TEMP], sy, st[ST_EPDOT] * dt);
        const double scale = (dep > 0.0 && q_tr > 0.0) ? sy / q_tr : 1.0;
        for (int k = 0; k < 9; k++) s_new[k] = s_tr[k] * scale;
      } else {
        for (int k = 0; k < 9; k++) s_new[k] = s_tr[k];
      }

      const double eta = 1.0 - Jtot;
      // specific internal energy of the EOS: elastic work, plastic work, and the heat that the
      // options let in (friction share, artificial viscosity)
      const double Em = (st[ST_SE] + st[ST_PD] + (friction_heat ? st[ST_FD] : 0.0) +
                         (visc_heat ? st[ST_VD] : 0.0)) / rmass[i];
      p = M.eos ? eos_us_up_pressure(M.rho0, M.c0, M.s, M.gamma0, eta, Em) : M.K * eta;
      if (failed && p < 0.0) p = 0.0;

      // Stress work of the step as the kinetic energy sees it: the stress forces of the force
      // calls at t(n) and t(n+1) act over this step's drift with v(n+1/2), and the force of a
      // stress P is the exact counterpart of V0 P : Fdot, so the work is
      // dt/2 (V(n) sigma(n) : D(n) + V(n+1) sigma(n+1) : D(n+1)), D(k) = sym(Fdot F(k)^-1).
      // Booking sigma(n) on the geometry of t(n+1) (a midpoint stress) left an error of first
      // order in dt in the energy balance (docs/numerics.md, "Energy balance and the time step").
      // (the half of sigma(n+1) is booked below, with the stress this force call carries: none
      // after a failure in this step). At a reference update the half of sigma(n) was taken on
      // the old reference, whose operator made the force of t(n).
      double wold = 0.0, wqold = 0.0;
      if (prev_stashed) {
        wold = prevwork[2 * i];
        wqold = prevwork[2 * i + 1];
      } else
        previous_half_work(state, i, wold, wqold);
      const double dWp = Vcur * sy * dep;
      st[ST_SE] += wold - dWp;
      st[ST_PD] += dWp;
      st[ST_HEAT] += M.beta * dWp;

      // Volumetric artificial (bulk) viscosity, in compression only, Abaqus/Explicit form:
      // q = rho c_d L b1 (-tr D) + rho (b2 L tr D)^2, L the particle's initial spacing V0^(1/dim).
      // It enters the Cauchy stress as -q I, so the pair force is the exact counterpart of its
      // stress power q (-tr D) V, booked here in ALLVD as the stress work above: the q of the
      // last and of this force call, each on its own geometry (q >= 0; the work of a step is
      // negative only where the compression of the last step turns into expansion).
      qv = 0.0;
      if (!visc_pairwise && trD < 0.0 && (M.bv1 > 0.0 || M.bv2 > 0.0)) {
        const double rho = rmass[i] / Vcur;
        qv = rho * Lc * (-trD) * (M.bv1 * M.cwave + M.bv2 * M.bv2 * Lc * (-trD));
      }
      const double dWq = wqold + 0.5 * dt * Vcur * qv * (-trD);
      if (dWq != 0.0) {
        st[ST_VD] += dWq;
        if (visc_heat) st[ST_HEAT] += dWq;
      }
      st[ST_QV] = qv;
      st[ST_EP] += dep;
      st[ST_EPDOT] = dep / dt;

      if (M.dmg && dep > 0.0 && !failed) {
        const double q = sqrt(1.5 * t_ddot(s_new, s_new));
        const double triax = (q > 0.0) ? -p / q : 0.0;
        JCFailure dp{M.d1, M.d2, M.d3, M.d4, M.d5, M.dcut};
        const double Ts = jc_homologous_temperature(st[ST_TEMP], M.Ttrans, M.Tmelt);
        const double dD = jc_damage_increment(dp, dep, triax, st[ST_EPDOT] / M.epdot0, Ts);
        if (dmg_passes > 0) domega[i] = dD;    // averaged over the kernel after the loop
        else st[ST_DAMAGE] += dD;
        if (triax < M.dcut) {    // flag where the cut-off acts: what it kept out of D
          st[ST_EPCUT] += dep;
          st[ST_DCUT] += dep / jc_failure_strain(dp, triax, st[ST_EPDOT] / M.epdot0, Ts);
        }
        if (dmg_passes == 0 && st[ST_DAMAGE] >= 1.0) {
          // failure: the stored deviatoric (and tensile volumetric) elastic energy is released
          st[ST_DAMAGE] = 1.0;
          const double Erel = failure_release(M, Vcur, s_new, p);
          if (p < 0.0) p = 0.0;
          t_zero(s_new);
          st[ST_SE] -= Erel;
          st[ST_DMD] += Erel;
        }
      }
      st[ST_SE] += 0.5 * dt * Vcur * (t_ddot(s_new, D) - p * trD);
      double s6[6];
      sym_to6(s_new, s6);
      for (int k = 0; k < 6; k++) st[S_XX + k] = s6[k];
      st[ST_PRESS] = p;
      // Recoverable elastic energy (ALLSE): what elastic unloading of the current stress to zero
      // would give back, deviatoric s:s/(4G) plus volumetric p^2/(2K) with the EOS bulk modulus
      // rho0 c0^2 at zero compression. The integrated stress work ST_SE also holds the work of
      // the Grueneisen energy term (heat turned into expansion), which no rebound recovers.
      const double Kv = M.eos ? M.rho0 * M.c0 * M.c0 : M.K;
      st[ST_SEREC] = Vcur * (t_ddot(s_new, s_new) / (4.0 * M.G) + p * p / (2.0 * Kv));
      if (M.cp > 0.0)
        st[ST_TEMP] = M.T0 + (st[ST_HEAT] + (friction_heat ? st[ST_FD] : 0.0)) / (rmass[i] * M.cp);
    } else {
      for (int k = 0; k < 9; k++) s_new[k] = s_old[k];
      qv = st[ST_QV];    // setup force call: the stress of the last step, viscous pressure included
    }

    qmises[i] = sqrt(1.5 * t_ddot(s_new, s_new));
    hgstiff[i] = hg_tangent ? tangent_shear_ratio(M, st) : 1.0;
    // first Piola-Kirchhoff P = J sigma F^-T, and M = P B^T used by the pair force
    double sig[9], P[9];
    for (int k = 0; k < 9; k++) sig[k] = s_new[k] - ((k % 4 == 0) ? p + qv : 0.0);
    t_mul_bt(sig, Finv, P);
    for (int k = 0; k < 9; k++) P[k] *= detF;
    t_mul_bt(P, Bmat[i], Mfor[i]);

    // mirror into the stock SMD per-atom arrays so stock computes can read them
    atom->eff_plastic_strain[i] = st[ST_EP];
    atom->eff_plastic_strain_rate[i] = st[ST_EPDOT];
    atom->damage[i] = st[ST_DAMAGE];
    atom->esph[i] = st[ST_SE] + st[ST_PD] + st[ST_VD] + st[ST_AE] + st[ST_DMD];
    double sig6[6];
    sym_to6(sig, sig6);
    for (int k = 0; k < 6; k++) atom->smd_stress[i][k] = sig6[k];

    const double vmag = sqrt(vest[i][0] * vest[i][0] + vest[i][1] * vest[i][1] + vest[i][2] * vest[i][2]);
    const double c = M.cwave * std::max(1.0, 1.0 / std::max(Jtot, 0.1));
    // CFL on the kernel support h = 2 r with the artificial-viscosity term of Monaghan (1992):
    // dt = h / (c (1 + 1.2 q1) + |v|); the fix applies its safety factor (default 0.1).
    // Without the viscosity term the 1100 m/s disc deck went unstable.
    // the compression rate max(0, -tr D) of the bulk viscosity's damping (both limits below)
    const double crate = visc_pairwise ? 0.0 : std::max(0.0, -st_trD(Fdot[i], Finv));
    double dti;
    if (visc_pairwise) {
      dti = 2.0 * std::min(radius[i], maxrad0) / (c * (1.0 + cfl_visc * M.q1) + vmag);
    } else {
      // bulk viscosity: the damped explicit limit (Abaqus/Explicit) dt = dt0 (sqrt(1 + xi^2) - xi)
      // with the fraction of critical damping xi = b1 + b2^2 L max(0, -tr D) / c_d
      // The elastic-pair hourglass spring (Ganzenmueller) stiffens the particle lattice by about
      // hg E on top of the dilatational modulus: measured, the energy drift of an elastic block
      // hit by a velocity step grew as (dt^2 hg) and matched between hg 1 and hg 10 with this
      // wave speed (absorb-block-2d.lammps: 2.8 % at hg 10 without it).
      const double chg = c * sqrt(1.0 + M.hg * M.E / (M.rho0 * M.cwave * M.cwave));
      const double xi = M.bv1 + M.bv2 * M.bv2 * Lc * crate / chg;
      dti = 2.0 * std::min(radius[i], maxrad0) / (chg + vmag) * (sqrt(1.0 + xi * xi) - xi);
    }
    dtlow = std::min(dtlow, dti);
    // Stability of the particle's own strain operator. The CFL above assumes the spacing of a
    // populated body; a particle at an edge with few partners and an ill-conditioned B changes
    // its F up to 10 times more per unit displacement (opwave up to 10 / spacing), and its stress
    // drives a mode of frequency up to about c opwave, which the explicit step must resolve:
    // dt < 2 / (c opwave) (sqrt(1 + xi^2) - xi), xi the damping fraction of the bulk viscosity in
    // that mode (L opwave / 2 times the Abaqus fraction, which assumes opwave = 2 / L). Without
    // it seed-2d at 1000 m/s blew up at safety 0.4 (an Al edge particle with 6 partners, opwave
    // 10 / spacing, at 1.7 x this limit: docs/numerics.md, "The seed-2d blow-up"). A failed
    // particle (D = 1: no deviatoric stress, pressure in compression only) is left out: failed
    // particles past 2.9 x the limit stayed bounded. This is a stability limit, taken with its own
    // margin (OP_MARGIN), not times the fix's safety factor; inside a body (opwave 0.35 /
    // spacing) it lies far above the CFL step.
    if (st[ST_DAMAGE] < 1.0 && opwave[i] > 0.0) {
      const double xis = visc_pairwise ? 0.0
          : 0.5 * Lc * opwave[i] * (M.bv1 + M.bv2 * M.bv2 * Lc * crate / c);
      dtstablow = std::min(dtstablow, OP_MARGIN * 2.0 / (c * opwave[i]) * (sqrt(1.0 + xis * xis) - xis));
    }
  }
  dtcfl = dtlow;
  dtstab = dtstablow;
  if (advance && dmg_passes > 0) nonlocal_damage(state);
}

// Nonlocal JC damage (dmgpasses n): a local damage law fails a band one particle wide whatever
// the spacing, so the failed volume follows the resolution (docs/numerics.md, "Where the numerical
// channels sit": 76-80 % of a seed Ti particle at 10 per diameter, 34-41 % at 20). Here D grows by
// the kernel average of the local increments dep / ep_f (n passes: about sqrt(n) x the kernel's
// width, a fixed length when n goes with the square of the resolution), the integral average of
// Pijaudier-Cabot and Bazant (1987), where the local law loads damage this step (the average
// grown everywhere failed whole seed Ti particles at 10 and 20 per diameter, the damage spreading
// past the triaxiality cut-off into compressed material). It is applied after the step's stress: a particle that
// reaches D = 1 here carries its stress through this step's force and loses it in the next
// constitutive update, its recoverable elastic energy booked in ALLDMD now, as in the local law.
void PairColdsprayTLSPH::nonlocal_damage(double **state)
{
  const int nlocal = atom->nlocal;
  // where the local law loads damage this step (plastic flow at a triaxiality above the cut-off):
  // only there does D grow, by the average, so damage does not spread into compressed or elastic
  // material the local law holds back
  std::vector<char> loading(nlocal);
  for (int i = 0; i < nlocal; i++) loading[i] = domega[i] > 0.0;
  std::vector<double> avg(nlocal);
  for (int pass = 0; pass < dmg_passes; pass++) {
    comm_mode = 3;
    comm->forward_comm(this, 1);
    kernel_average(domega.data(), avg.data());
    std::copy(avg.begin(), avg.end(), domega.begin());
  }
  comm_mode = 0;
  const int *type = atom->type;
  const double *vfrac = atom->vfrac;
  for (int i = 0; i < nlocal; i++) {
    const Material &M = mat[type[i]];
    double *st = state[i];
    if (!M.set || !M.dmg || !loading[i] || st[ST_DAMAGE] >= 1.0) continue;    // loading: average > 0
    st[ST_DAMAGE] += domega[i];
    if (st[ST_DAMAGE] >= 1.0) {
      st[ST_DAMAGE] = 1.0;
      double s[9];
      sym_from6(&st[S_XX], s);
      const double p = st[ST_PRESS];
      const double Vcur = vfrac[i] * t_det(Fdef[i]);
      const double Erel = failure_release(M, Vcur, s, p);
      st[ST_SE] -= Erel;
      st[ST_DMD] += Erel;
      const double Kv = M.eos ? M.rho0 * M.c0 * M.c0 : M.K;
      st[ST_SEREC] = p > 0.0 ? Vcur * p * p / (2.0 * Kv) : 0.0;    // what the failed state keeps
    }
    atom->damage[i] = st[ST_DAMAGE];
  }
}

void PairColdsprayTLSPH::force_pass(double **state, bool advance)
{
  double **x0 = atom->x0;
  const int inum = (int) rowlist.size();
  int *ilist = rowlist.data();
  double **x = atom->x, **vest = atom->v, **f = atom->f;
  double **vpred = atom->vest;
  double *damage = atom->damage, *plastic = atom->eff_plastic_strain;
  double *vfrac = atom->vfrac, *radius = atom->radius, *rmass = atom->rmass;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const double dt = update->dt;
  double **chan = fixint->chan;

  // Pair terms of entry kp of owner i, NPAIRBUF values: the force on i (0-2; minus on j), its
  // hourglass (3-5) and pairwise-viscosity (6-8) parts, and their powers at v(n+1/2), half of
  // each pair's (9, 10). false: nothing to add (coincident particles).
  auto pair_terms = [&](int i, int kp, double *out) -> bool {
      const Material &Mi = mat[type[i]];
      const Partner &P = partners[kp];
      const int j = P.j;
      double X[3];
      ref_vector(x0, i, j, X);
      const double R2 = R2_of(X), w = P.w;
      const double h = radius[i] + radius[j];
      const Material &Mj = mat[type[j]];
      const double *g = P.g;
      const double xij[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      const double r = sqrt(xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2]);
      if (r <= 0.0) return false;
      const double vij[3] = {vest[j][0] - vest[i][0], vest[j][1] - vest[i][1],
                             vest[j][2] - vest[i][2]};
      const double ViVj = vfrac[i] * vfrac[j];

      // stress force: V_i V_j (M_i + M_j) gradW
      double Msum[9], fs[3];
      for (int k = 0; k < 9; k++) Msum[k] = Mfor[i][k] + Mfor[j][k];
      t_apply(Msum, g, fs);
      for (int k = 0; k < 3; k++) fs[k] *= ViVj;

      // hourglass control, Ganzenmueller 2015 (CMAME 286, Eq. 23-25)
      double fhg[3] = {0.0, 0.0, 0.0};
      const double alpha = 0.5 * (Mi.hg + Mj.hg);
      const bool hg_on = alpha > 0.0 || (hg_viscous == 2 && Mi.hgv + Mj.hgv > 0.0);
      if (hg_on && valid[i] != 0.0 && valid[j] != 0.0) {
        // failed particles get no hourglass stiffness, as they carry no deviatoric stress;
        // without this, 1100 m/s impacts with damage went unstable at the stock CFL step
        const double intact = hg_damage == 0 ? (1.0 - damage[i]) * (1.0 - damage[j])
            : hg_damage == 1 ? 1.0 - std::max(damage[i], damage[j])
            : (damage[i] < 1.0 && damage[j] < 1.0) ? 1.0 : 0.0;
        double coef;
        if (hg_viscous == 2 && std::max(plastic[i], plastic[j]) > HG_PLASTIC_STRAIN) {
          // Plastic pairs, dissipative: a viscous stress alpha_v rho c on the rate of the pair's
          // error (no time step in it), applied only when the pair force opposes the relative
          // velocity of the pair along its axis, both at force time and in the booking velocity,
          // so its power is <= 0 in every pair: it only dissipates (ALLAE >= 0 per pair).
          // Current frame: (L x_ij - v_ij), the pair's non-affine velocity now. The reference form
          // (Fdot X_ij - v_ij) = (L x_ij - v_ij) + L (F X_ij - x_ij) also damps the error the pair
          // has accumulated since the last reference update, moved with the flow (and rotation).
          // The mean of the two ends, (1/2 (L_i + L_j) x_ij - v_ij) . x_ij, is the two-point
          // trapezoidal prediction of v_ij: zero for any second-order velocity field where L is
          // exact (inside a body), so only non-smooth motion is damped
          // (tests/test_plugin_hourglass_fields.py).
          const double ri = hg_current ? error_along(Lcur[i], xij, vij, xij) : error_along(Fdot[i], X, vij, xij);
          const double rj = hg_current ? error_along(Lcur[j], xij, vij, xij) : error_along(Fdot[j], X, vij, xij);
          coef = -0.5 * intact * viscous_hg_coefficient(i, j, w, R2, false) * (ri + rj) / (r * r);
          // Tangent stiffness: in a yielding particle an hourglass mode is resisted by the
          // elastic-plastic shear modulus G_ep = G H / (3G + H), not by G, so its critical damping
          // scales with sqrt(rho G_ep), not with rho c: the wave speed is scaled by sqrt(G_ep / G).
          if (hg_tangent) coef *= 0.5 * (hgstiff[i] + hgstiff[j]);
          // Explicit damper limit: the kicks of a damper c on its pair change the pair's velocity by
          // -c dt / m per step, and a particle's pairs together by at most 2 dt sum_j c_ij / m_i
          // (Gershgorin), so at dt hgrate <= HG_DAMP_MAX no mode is pushed past zero and the kicks
          // only take energy out. A pair whose reference distance R is tiny has c ~ W(0) / R without
          // bound: two detached substrate particles that had passed through each other got each
          // other as partners 2.2 nm (2e-3 spacings) apart at a reference update, dt c_ij / m_i 8.7
          // (dt hgrate 0.04 inside a body); their velocity went x -7.7, then x -16 per step, and the
          // control put 1e-2 J into the substrate in 3 steps (docs/numerics.md, "The cu-cu-3d
          // blow-up at 16 per diameter").
          coef *= damper_limit(dt, hgrate[i], hgrate[j]);
          if (hg_flow > 0.0) {
            // Flow-stress bound: the pair's hourglass traction tau = hgv rho c (error rate) [Pa]
            // saturates at qc = hgflow x (mean von Mises stress of the pair), as the material's own
            // deviatoric stress does at yield: small (noise) rates keep the full rho c damping, fast
            // non-affine flow in a shear zone meets at most the flow stress. A factor in (0, 1]:
            // the sign of the force, so its dissipation, is unchanged; no time step in it.
            const double tau = std::fabs(coef) * r / (ViVj * w / sqrt(R2));
            const double qc = hg_flow * 0.5 * (qmises[i] + qmises[j]);
            coef *= (qc > 0.0) ? qc / (qc + tau) : 0.0;
          }
          const double ve[3] = {vpred[j][0] - vpred[i][0], vpred[j][1] - vpred[i][1],
                                vpred[j][2] - vpred[i][2]};
          const double vxn = vij[0] * xij[0] + vij[1] * xij[1] + vij[2] * xij[2];
          const double vxe = ve[0] * xij[0] + ve[1] * xij[1] + ve[2] * xij[2];
          if (!(coef * vxn > 0.0 && coef * vxe > 0.0)) coef = 0.0;
        } else if (hg_viscous == 1 && std::max(plastic[i], plastic[j]) > HG_PLASTIC_STRAIN) {
          // Plastic pairs: the error against the reference configuration also holds the plastic
          // flow inside the kernel; an elastic spring on it stores that flow as energy and gives
          // it back (it tripled the rebound speed of the 500 m/s parity sphere, measured). Damp
          // the rate of the error instead, with a viscous stress rho c (rate) (idea as in stock
          // smd/tlsph, our own form): it only dissipates, booked in ALLAE.
          const double ri = error_along(Fdot[i], X, vij, xij), rj = error_along(Fdot[j], X, vij, xij);
          // Explicit damper limit: a rate dt x sum_j c_ij / m above ~1 flips the hourglass
          // velocity every step (measured: 3D seed layout, 8 per diameter, 1100 m/s, blew up at
          // 1.4 after reference updates compressed the reference). At HG_DAMP_MAX a pure pair
          // mode is removed within one step, the most an explicit damper can do.
          const double cap = damper_limit(dt, hgrate[i], hgrate[j]);
          coef = -0.5 * cap * intact * viscous_hg_coefficient(i, j, w, R2) * (ri + rj) / (r * r);
        } else {
          const double di = error_along(Fdef[i], X, xij, xij) / r, dj = error_along(Fdef[j], X, xij, xij) / r;
          const double Eav = 0.5 * (Mi.E + Mj.E);
          coef = -0.5 * alpha * intact * ViVj * w * Eav / R2 * (di + dj) / r;
        }
        for (int k = 0; k < 3; k++) fhg[k] = coef * xij[k];
      }

      // artificial viscosity (Monaghan 1992, acting on approaching partners); Monaghan's
      // smoothing length is half the kernel support h = r_i + r_j
      double fv[3] = {0.0, 0.0, 0.0};
      const double vx = vij[0] * xij[0] + vij[1] * xij[1] + vij[2] * xij[2];
      const double q1 = 0.5 * (Mi.q1 + Mj.q1), q2 = 0.5 * (Mi.q2 + Mj.q2);
      if (visc_pairwise && vx < 0.0 && (q1 > 0.0 || q2 > 0.0)) {
        const double hs = 0.5 * h;
        const double mu = hs * vx / (r * r + 0.01 * hs * hs);
        const double rho = 0.5 * (rmass[i] / vfrac[i] + rmass[j] / vfrac[j]);
        const double c = 0.5 * (Mi.cwave + Mj.cwave);
        const double Q = rho * (-q1 * c * mu + q2 * mu * mu);
        double R2v, wv, dw;    // the kernel slope, only here
        kernel_of(X, h, dim, R2v, wv, dw);
        const double coef = ViVj * Q * dw / r;
        for (int k = 0; k < 3; k++) fv[k] = coef * xij[k];
      }

      for (int k = 0; k < 3; k++) {
        out[k] = fs[k] + fhg[k] + fv[k];
        out[3 + k] = fhg[k];
        out[6 + k] = fv[k];
      }
      // exact work booking (fix coldspray/integrate books it in its kicks): the channel's force
      // on each particle, and the pair's dissipated power at the force-time velocity v(n+1/2),
      // F_ij . (v_j - v_i), half to each particle
      out[9] = 0.5 * (fhg[0] * vij[0] + fhg[1] * vij[1] + fhg[2] * vij[2]);
      out[10] = 0.5 * (fv[0] * vij[0] + fv[1] * vij[1] + fv[2] * vij[2]);
      return true;
  };
  // what one entry adds to particle i: +F on its owner, -F on its partner; the powers to both
  auto add_entry = [&](int i, const double *b, bool owner) {
    const double sgn = owner ? 1.0 : -1.0;
    for (int k = 0; k < 3; k++) f[i][k] += sgn * b[k];
    if (!advance) return;
    double *ae = &chan[i][CH_AE * CHAN_STRIDE], *vd = &chan[i][CH_VD * CHAN_STRIDE];
    for (int k = 0; k < 3; k++) {
      ae[k] += sgn * b[3 + k];
      vd[k] += sgn * b[6 + k];
    }
    ae[3] += b[9];
    vd[3] += b[10];
  };

  if (nthreads > 1) {
    // Threads (rblock, xlist in the header): the terms of the cross entries first, then each block
    // on one thread: a particle takes the cross entries of earlier blocks, its block's entries in
    // the one-thread scatter, then the cross entries of later blocks, so every sum keeps entry order
    // (bit-identical to one thread). A cross entry with nothing to add holds zeros (adding +0 to a
    // sum that started at +0 changes no bit).
    if (gather_dirty) build_gather();
    const int nx = (int) xlist.size(), nb = (int) rblock.size() - 1;
    xbuf.resize(NPAIRBUF * (size_t) nx);
    double *xb = xbuf.data();
#pragma omp parallel num_threads(nthreads)
    {
#pragma omp for schedule(dynamic, 64)
      for (int x = 0; x < nx; x++) {
        double *b = &xb[NPAIRBUF * (size_t) x];
        if (!pair_terms(xown[x], xlist[x], b)) std::fill(b, b + NPAIRBUF, 0.0);
      }
#pragma omp for schedule(static, 1)
      for (int blk = 0; blk < nb; blk++) {
        auto side = [&](int i, int g) { add_entry(i, &xb[NPAIRBUF * (size_t) xidx[gentry[g]]], false); };
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          for (int g = gstart[i]; g < xbefore[i]; g++) side(i, g);
        }
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          for (int kp = pstart[ii]; kp < pstart[ii + 1]; kp++) {
            if (xidx[kp] >= 0) {
              add_entry(i, &xb[NPAIRBUF * (size_t) xidx[kp]], true);
              continue;
            }
            double b[NPAIRBUF];
            if (!pair_terms(i, kp, b)) continue;
            const int j = partners[kp].j;
            add_entry(i, b, true);
            if (j < nlocal) add_entry(j, b, false);
          }
        }
        for (int ii = rblock[blk]; ii < rblock[blk + 1]; ii++) {
          const int i = ilist[ii];
          for (int g = xafter[i]; g < gstart[i + 1]; g++) side(i, g);
        }
      }
      // owned particles without a row: only cross entries
#pragma omp for schedule(static)
      for (int i = 0; i < nlocal; i++)
        if (pblock[i] < 0)
          for (int g = gstart[i]; g < gstart[i + 1]; g++) add_entry(i, &xb[NPAIRBUF * (size_t) xidx[gentry[g]]], false);
    }
    return;
  }

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    for (int kp = pstart[ii]; kp < pstart[ii + 1]; kp++) {
      double b[NPAIRBUF];
      if (!pair_terms(i, kp, b)) continue;
      const int j = partners[kp].j;
      add_entry(i, b, true);
      if (j < nlocal) add_entry(j, b, false);
    }
  }
}

void PairColdsprayTLSPH::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (!fixint) error->all(FLERR, "pair coldspray/tlsph: fix coldspray/integrate is missing");
  double **state = fixint->state;
  grow_work();
  const bool advance = !update->setupflag;

  // The cache is keyed on the neighbour-list build count, which Neighbor::init() resets at every
  // `run` that re-initialises (atoms may have been re-sorted since): rebuild at every setup, so a
  // second `run` in one deck never reuses partners indexed for the old atom order.
  if (update->setupflag || partners_ncalls != neighbor->ncalls || rows_nlocal != atom->nlocal)
    build_partners();
  deformation_pass(state);
  // a pending reference update waits for the first reneighboured step of the next run (the
  // setup force call of a `run` is not a step)
  if (update_pending && advance && neighbor->ago == 0) {
    comm_mode = 1;
    comm->forward_comm(this, 9);
    // the stress work half of the last force call, on the reference that made that force
    prevwork.assign(2 * (size_t) atom->nlocal, 0.0);
#pragma omp parallel for num_threads(nthreads) schedule(static)
    for (int i = 0; i < atom->nlocal; i++)
      if (valid[i] != 0.0 && mat[atom->type[i]].set) previous_half_work(state, i, prevwork[2 * i], prevwork[2 * i + 1]);
    prev_stashed = true;
    reference_update(state);
    update_pending = 0;
    std::fill(body_due.begin(), body_due.end(), 0);
    nupdates++;
    build_partners(true);
    deformation_pass(state);
  }
  constitutive_update(state, advance);
  prev_stashed = false;
  comm_mode = 0;
  comm->forward_comm(this);
  force_pass(state, advance);
  heat_conduction(state, advance);

  if (refupdate_strain > 0.0 && advance) {
    // largest measure per body (one slot for all bodies with refbodies all)
    const int nslot = ref_per_body ? (int) maxmol + 1 : 1;
    std::vector<double> dmax(nslot, 0.0), dall(nslot, 0.0);
    const int nlocal = atom->nlocal;
    tagint *molecule = atom->molecule;
    int bad = nlocal;    // first particle with a molecule ID beyond the slots
    // each thread's largest measures, then the largest of those: a maximum is exact in any order
#pragma omp parallel num_threads(nthreads)
    {
      std::vector<double> mine(nslot, 0.0);
      int mybad = nlocal;
#pragma omp for schedule(static) nowait
      for (int i = 0; i < nlocal; i++) {
        const tagint mol = molecule[i];
        if (ref_per_body && (mol < 0 || mol > maxmol)) {
          mybad = std::min(mybad, i);
          continue;
        }
        const int b = ref_per_body ? (int) mol : 0;
        mine[b] = std::max(mine[b], reference_measure(i));
      }
#pragma omp critical
      {
        for (int b = 0; b < nslot; b++) dmax[b] = std::max(dmax[b], mine[b]);
        bad = std::min(bad, mybad);
      }
    }
    if (bad < nlocal)
      error->one(FLERR, "pair_style coldspray/tlsph refbodies each: molecule ID {} appeared after the run "
                 "started (largest at its start: {})", molecule[bad], maxmol);
    MPI_Allreduce(dmax.data(), dall.data(), nslot, MPI_DOUBLE, MPI_MAX, world);
    for (int b = 0; b < nslot; b++)
      if (dall[b] > refupdate_strain) {
        update_pending = 1;
        if (ref_per_body) body_due[b] = 1;
      }
  }
}

// Deformation measure of the reference-update trigger. gradient: |F - I| (Frobenius), which
// counts rigid rotation (0.3 at about 12 degrees); stretch: the largest deviation of a principal
// stretch of U (F = R U) from 1, max(lambda_max - 1, 1 - lambda_min), blind to rotation.
double PairColdsprayTLSPH::reference_measure(int i) const
{
  const double *F = Fdef[i];
  if (ref_stretch) {
    double lmin, lmax;
    t_stretch_range(F, lmin, lmax);
    return std::max(lmax - 1.0, 1.0 - lmin);
  }
  double s = 0.0;
  for (int k = 0; k < 9; k++) {
    const double d = F[k] - ((k % 4 == 0) ? 1.0 : 0.0);
    s += d * d;
  }
  return sqrt(s);
}

int PairColdsprayTLSPH::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  if (comm_mode == 3) {    // nonlocal damage pass: the increments being averaged
    for (int ii = 0; ii < n; ii++) buf[m++] = domega[list[ii]];
    return m;
  }
  if (comm_mode == 2) {    // heat conduction pass: temperature and kernel moment
    for (int ii = 0; ii < n; ii++)
      for (int k = 0; k < COND_FIELDS; k++) buf[m++] = tcond[COND_FIELDS * list[ii] + k];
    return m;
  }
  for (int ii = 0; ii < n; ii++) {
    const int j = list[ii];
    for (int k = 0; k < 9; k++) buf[m++] = Fdef[j][k];
    if (comm_mode == 0) {
      for (int k = 0; k < 9; k++) buf[m++] = Mfor[j][k];
      buf[m++] = atom->damage[j];
      buf[m++] = valid[j];
      buf[m++] = hgrate[j];
      for (int k = 0; k < 9; k++) buf[m++] = Fdot[j][k];
      buf[m++] = atom->eff_plastic_strain[j];
      // L and the von Mises stress only for the options that read them at ghosts: 10 doubles
      // per ghost and step less by default (comm_forward is the largest message)
      if (hg_current)
        for (int k = 0; k < 9; k++) buf[m++] = Lcur[j][k];
      if (hg_flow > 0.0) buf[m++] = qmises[j];
      if (hg_tangent) buf[m++] = hgstiff[j];
    }
  }
  return m;
}

void PairColdsprayTLSPH::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  const int last = first + n;
  if (comm_mode == 3) {
    for (int i = first; i < last; i++) domega[i] = buf[m++];
    return;
  }
  if (comm_mode == 2) {
    for (int i = first; i < last; i++)
      for (int k = 0; k < COND_FIELDS; k++) tcond[COND_FIELDS * i + k] = buf[m++];
    return;
  }
  for (int i = first; i < last; i++) {
    for (int k = 0; k < 9; k++) Fdef[i][k] = buf[m++];
    if (comm_mode == 0) {
      for (int k = 0; k < 9; k++) Mfor[i][k] = buf[m++];
      atom->damage[i] = buf[m++];
      valid[i] = buf[m++];
      hgrate[i] = buf[m++];
      for (int k = 0; k < 9; k++) Fdot[i][k] = buf[m++];
      atom->eff_plastic_strain[i] = buf[m++];
      if (hg_current)
        for (int k = 0; k < 9; k++) Lcur[i][k] = buf[m++];
      if (hg_flow > 0.0) qmises[i] = buf[m++];
      if (hg_tangent) hgstiff[i] = buf[m++];
    }
  }
}

double PairColdsprayTLSPH::memory_usage()
{
  // the gather lists and pair buffer exist only with more than one thread
  const double gather = (double) (gown.capacity() + gstart.capacity() + gsplit.capacity() + gentry.capacity()) *
          sizeof(int) + (double) gowner.capacity() * sizeof(int) + (double) xbuf.capacity() * sizeof(double) +
      (double) (xidx.capacity() + xlist.capacity() + xown.capacity() + xbefore.capacity() + xafter.capacity() + pblock.capacity()) * sizeof(int);
  return 40.0 * nmax * sizeof(double) + 9.0 * nmax_lcur * sizeof(double) + (double) partners.capacity() * sizeof(Partner) +
      (double) opwave.capacity() * sizeof(double) +
      (double) shapeA.capacity() * sizeof(double) + gather;
}

void *PairColdsprayTLSPH::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "dt_cfl") == 0) return (void *) &dtcfl;
  if (strcmp(name, "partner_builds") == 0) return (void *) &partner_builds;
  if (strcmp(name, "run_memory") == 0) {
    run_memory = memory_usage();
    return (void *) &run_memory;
  }
  return nullptr;
}

// Kernel average of the plastic strain (bondmeasure kernel of coldspray/contact): with the
// reference kernel W_ij of the stress pass and the particle itself at W(0),
//   epbar_i = sum_j V_j W_ij ep_j / sum_j V_j W_ij   (j over i and its body partners).
// A particle's own strain at 8 per diameter is a one-particle layer at the interface, set by the
// particle-scale modes the hourglass control acts on (docs/numerics.md, "The critical velocity's
// sensitivity on the numerics"); the average reads the field over the kernel support (about two
// spacings) instead. Partners with a failed particle (damage 1) are left out, as in conduction.
// The caller gives ghost values: the stress pass forwards the plastic strain after the
// constitutive update; a second pass takes the first pass's averages, forwarded by the caller.
void PairColdsprayTLSPH::kernel_average(const double *ep, double *out) const
{
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const double *vfrac = atom->vfrac, *damage = atom->damage,
               *radius = atom->radius;
  std::vector<double> num(nlocal, 0.0), den(nlocal, 0.0);
  const int inum = (int) rowlist.size();
  for (int ii = 0; ii < inum; ii++) {
    const int i = rowlist[ii];
    double w0, dw0;
    wendland(0.0, 2.0 * radius[i], dim, w0, dw0);
    num[i] += vfrac[i] * w0 * ep[i];
    den[i] += vfrac[i] * w0;
    if (damage[i] >= 1.0) continue;
    for (int kp = pstart[ii]; kp < pstart[ii + 1]; kp++) {
      const Partner &P = partners[kp];
      const int j = P.j;
      if (damage[j] >= 1.0) continue;
      num[i] += vfrac[j] * P.w * ep[j];
      den[i] += vfrac[j] * P.w;
      if (j < nlocal) {    // a pair of two owned particles is stored once
        num[j] += vfrac[i] * P.w * ep[i];
        den[j] += vfrac[i] * P.w;
      }
    }
  }
  for (int i = 0; i < nlocal; i++) out[i] = den[i] > 0.0 ? num[i] / den[i] : ep[i];
}
