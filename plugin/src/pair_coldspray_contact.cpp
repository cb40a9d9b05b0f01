// SPDX-License-Identifier: GPL-2.0-or-later
// pair_style coldspray/contact [mu <default 0.3>] [kfac <default 1.0>] [law penalty|hertz]
//                              [tangential spring|rate] [ktratio <default 0.8>] [shearlimit none|flow]
//                              [bondmeasure particle|kernel] [bondpasses <n, default 1>]
// pair_coeff I J E <modulus> [mu <v>] [kfac <v>] [bond_strain <eps_b> bond_strength <sigma_c> bond_energy <G_c>]
//
// Acts only between particles of different molecule IDs. Normal force: linear penalty
//   F_n = kfac * E * A_c / l0 * delta,  delta = rc_i + rc_j - r,  l0 = rc_i + rc_j,
// with A_c = l0^2 in 3D and A_c = l0 * (unit thickness) in 2D, so the contact is as stiff as a
// slab of material of thickness l0 in both dimensions (a 3D Hertz law used per unit thickness
// is about 1/l0 too soft in SI units). Tangential (`tangential spring`, default): a stick spring
// per touching pair, F_t = -k_t xi with xi the pair's elastic tangential displacement (history in
// fix NEIGH_HISTORY; turned into the current tangent plane and advanced by v_t dt each step) and
// k_t = ktratio x the normal stiffness, scaled back to the Coulomb limit |F_t| = mu F_n when the
// pair slips (Cundall & Strack 1979): no time step in the stick law. `tangential rate`: the older
// |F_t| = mu F_n capped at the force that would stop the relative sliding of the pair within two
// steps. Elastic contact energy (normal, and the stick springs') goes to ALLCE, the friction work
// less what the springs hold to ALLFD. `shearlimit flow`: the friction force of a pair is also at
// most tau_max A_c, tau_max = sigma_flow / sqrt(3) of the softer of the two particles (their
// current Johnson-Cook flow stress, von Mises shear yield), A_c the area of the penalty law: at
// GPa contact pressures mu p exceeds what the metal can carry in shear, and the interface slides
// by shearing the softer metal (the TAUMAX cap of Abaqus' Coulomb friction). The capped part
// slips and is booked in ALLFD like Coulomb slip.
// law hertz (3D only): F_n = 4/3 E sqrt(r_geom) delta^1.5 with r_geom = rc_i rc_j / (rc_i + rc_j)
// and E the effective contact modulus E* (Johnson, Contact Mechanics 1985, Eq. 4.23); stock
// smd/hertz with parameter K corresponds to E = 0.8 K. Energy 8/15 E sqrt(r_geom) delta^2.5.
// Default mu = 0.3: a common value for Ti/Ti and Al/Ti sliding in cold-spray impact models
// (e.g. Yu et al., Surf. Coat. Technol. 2013; Abaqus studies of the seed paper's kind).
//
// Interface bonding (bond_strain given for the type pair; see plugin/README.md):
// a contact pair of two bodies becomes BONDED when it is in compressive contact (r < l0) and the
// equivalent plastic strain of both particles is at least eps_b (fresh metal: the oxide film is
// broken up by the interface stretching that plastic flow brings). A bonded pair carries a
// bilinear cohesive law on its normal opening u = r - l0 beyond touching (the zero-force distance
// of the penalty law; r_b, the distance at bonding, is stored for diagnostics):
//   T = K u up to sigma_c at u0 = sigma_c / K, K = kfac E / l0 (as stiff as the penalty, so a
//   bonded pair is one linear spring through r = l0), then linear softening to zero at
//   uc = 2 G_c / sigma_c; damage follows the largest opening reached, unloading along the secant.
// Force = T A_c (A_c as the penalty law). Normal-only: no tangential bond stiffness (friction acts
// while the pair overlaps). Bonds live in the per-atom state of fix coldspray/integrate
// (partner tag, r_b, largest opening), so they survive neighbour-list rebuilds and migrate with
// the atoms; the neighbour cutoff of a bonding type pair is 2 max(rc) + uc, so a bonded pair stays
// in the list until it is fully broken (then the slot is freed; the pair may bond again if the
// criterion holds again). ALLBE (secant elastic energy of the bonds) and ALLBD (fracture work
// dissipated, D(u_max) = area under the envelope minus the secant triangle, G_c A_c at full
// separation) are booked half to each particle.
// bondmeasure: the plastic strain the criterion reads. particle (default): each particle's own;
// kernel: its kernel average over the particle's body partners in pair coldspray/tlsph
// (PairColdsprayTLSPH::kernel_average), the strain field over about two spacings rather than the
// one-particle layer that the hourglass control acts on. bondpasses n: the kernel average applied n
// times (a wider filter, about sqrt(n) x the kernel's width; n proportional to the square of the
// resolution keeps its physical width).

#include "pair_coldspray_contact.h"

#include "coldspray_state.h"
#include "coldspray_threads.h"
#include "fix_coldspray_integrate.h"
#include "neigh_history_view.h"
#include "pair_coldspray_tlsph.h"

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
#include <limits>
#include <vector>

using namespace LAMMPS_NS;
using namespace coldspray;

PairColdsprayContact::PairColdsprayContact(LAMMPS *lmp) :
    Pair(lmp), Ec(nullptr), mu(nullptr), kfac(nullptr), mu_default(0.3), kfac_default(1.0),
    maxrad(0.0), dtcfl(std::numeric_limits<double>::max()), hertz(0), spring(1), ktratio(0.8),
    shearlimit(0), bond_kernel(0), bond_passes(1), tlsph(nullptr), fix_history(nullptr), fixint(nullptr),
    bstrain(nullptr), bstrength(nullptr), benergy(nullptr), bondany(0), nmax_bond(0),
    bond_ep(nullptr), bond_free(nullptr), tau_flow(nullptr), nformed(0), nbroken(0), noverflow(0), overflow_warned(0)
{
  comm_forward = 3;
  single_enable = 0;
  restartinfo = 0;
  no_virial_fdotr_compute = 1;
  // spring-law history: j's view of a pair is not simply minus i's (transfer_history); kept for
  // every listed pair that the pass marked touching (no use of the neighbour build's contact bit)
  nondefault_history_transfer = 1;
  beyond_contact = 1;
  // a placeholder for fix NEIGH_HISTORY, created now so that the fix keeps this place in the fix
  // list (as LAMMPS' granular pairs do); replaced at init when the spring law is on. One fixed ID
  // (not numbered per pair instance), so a restart file's history finds its fix in a new process.
  if (modify->get_fix_by_id(HISTORY_ID) || modify->get_fix_by_id(std::string(HISTORY_ID) + "_DUMMY"))
    error->all(FLERR, "pair_style coldspray/contact: only one coldspray/contact style per run");
  modify->add_fix(std::string(HISTORY_ID) + "_DUMMY all DUMMY");
}

PairColdsprayContact::~PairColdsprayContact()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(Ec);
    memory->destroy(mu);
    memory->destroy(kfac);
    memory->destroy(bstrain);
    memory->destroy(bstrength);
    memory->destroy(benergy);
  }
  memory->destroy(bond_ep);
  memory->destroy(bond_free);
  memory->destroy(tau_flow);
  const std::string hid = fix_history ? std::string(HISTORY_ID) : std::string(HISTORY_ID) + "_DUMMY";
  if (modify->get_fix_by_id(hid)) modify->delete_fix(hid);
}

void PairColdsprayContact::transfer_history(double *source, double *target, int, int)
{
  for (int a = 0; a < 3; a++) target[a] = -source[a];
  target[3] = source[3];
}

void PairColdsprayContact::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "coldspray/contact:setflag");
  memory->create(cutsq, n + 1, n + 1, "coldspray/contact:cutsq");
  memory->create(Ec, n + 1, n + 1, "coldspray/contact:E");
  memory->create(mu, n + 1, n + 1, "coldspray/contact:mu");
  memory->create(kfac, n + 1, n + 1, "coldspray/contact:kfac");
  memory->create(bstrain, n + 1, n + 1, "coldspray/contact:bond_strain");
  memory->create(bstrength, n + 1, n + 1, "coldspray/contact:bond_strength");
  memory->create(benergy, n + 1, n + 1, "coldspray/contact:bond_energy");
  for (int i = 0; i <= n; i++)
    for (int j = 0; j <= n; j++) {
      setflag[i][j] = 0;
      bstrain[i][j] = -1.0;
      bstrength[i][j] = benergy[i][j] = 0.0;
    }
}

void PairColdsprayContact::settings(int narg, char **arg)
{
  // a keyword with two values: 0 for the first, 1 for the second
  auto either = [&](int iarg, const char *a, const char *b) {
    if (strcmp(arg[iarg + 1], a) == 0) return 0;
    if (strcmp(arg[iarg + 1], b) != 0)
      error->all(FLERR, "pair_style coldspray/contact: {} must be {} or {}, got {}", arg[iarg], a, b, arg[iarg + 1]);
    return 1;
  };
  for (int iarg = 0; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg) error->all(FLERR, "pair_style coldspray/contact: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "mu") == 0) mu_default = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    else if (strcmp(arg[iarg], "kfac") == 0)
      kfac_default = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    else if (strcmp(arg[iarg], "law") == 0)
      hertz = either(iarg, "penalty", "hertz");
    else if (strcmp(arg[iarg], "tangential") == 0)
      spring = 1 - either(iarg, "spring", "rate");
    else if (strcmp(arg[iarg], "ktratio") == 0) {
      ktratio = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(ktratio > 0.0))
        error->all(FLERR, "pair_style coldspray/contact: ktratio must be > 0, got {}", ktratio);
    } else if (strcmp(arg[iarg], "shearlimit") == 0)
      shearlimit = either(iarg, "none", "flow");
    else if (strcmp(arg[iarg], "bondmeasure") == 0)
      bond_kernel = either(iarg, "particle", "kernel");
    else if (strcmp(arg[iarg], "bondpasses") == 0) {
      bond_passes = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (bond_passes < 1 || bond_passes > 100)
        error->all(FLERR, "pair_style coldspray/contact: bondpasses must be 1-100, got {}", arg[iarg + 1]);
    } else
      error->all(FLERR, "pair_style coldspray/contact: unknown keyword {}; use mu, kfac, law, tangential, "
                 "ktratio, shearlimit, bondmeasure or bondpasses", arg[iarg]);
  }
}

void PairColdsprayContact::coeff(int narg, char **arg)
{
  if (narg < 4 || strcmp(arg[2], "E") != 0)
    error->all(FLERR, "pair_coeff I J coldspray/contact E <modulus> [mu <v>] [kfac <v>]");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  double e = utils::numeric(FLERR, arg[3], false, lmp);
  double m = mu_default, kf = kfac_default;
  double eb = -1.0, sc = -1.0, gc = -1.0;
  for (int k = 4; k < narg; k += 2) {
    if (k + 1 >= narg) error->all(FLERR, "pair_coeff coldspray/contact: {} needs a value", arg[k]);
    if (strcmp(arg[k], "mu") == 0) m = utils::numeric(FLERR, arg[k + 1], false, lmp);
    else if (strcmp(arg[k], "kfac") == 0) kf = utils::numeric(FLERR, arg[k + 1], false, lmp);
    else if (strcmp(arg[k], "bond_strain") == 0) eb = utils::numeric(FLERR, arg[k + 1], false, lmp);
    else if (strcmp(arg[k], "bond_strength") == 0) sc = utils::numeric(FLERR, arg[k + 1], false, lmp);
    else if (strcmp(arg[k], "bond_energy") == 0) gc = utils::numeric(FLERR, arg[k + 1], false, lmp);
    else error->all(FLERR, "pair_coeff coldspray/contact: unknown keyword {}; use mu, kfac, bond_strain, "
                    "bond_strength or bond_energy", arg[k]);
  }
  if (e <= 0.0 || m < 0.0 || kf <= 0.0)
    error->all(FLERR, "pair_coeff coldspray/contact: need E > 0, mu >= 0, kfac > 0");
  const bool bonds = eb >= 0.0 || sc >= 0.0 || gc >= 0.0;
  if (bonds && (eb < 0.0 || sc <= 0.0 || gc <= 0.0))
    error->all(FLERR, "pair_coeff coldspray/contact: bonding needs bond_strain >= 0, bond_strength > 0 "
               "[Pa] and bond_energy > 0 [J/m^2] together (got {} {} {})", eb, sc, gc);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      Ec[i][j] = e;
      mu[i][j] = m;
      kfac[i][j] = kf;
      bstrain[i][j] = bonds ? eb : -1.0;
      bstrength[i][j] = bonds ? sc : 0.0;
      benergy[i][j] = bonds ? gc : 0.0;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "pair_coeff coldspray/contact: no type pair matched");
}

void PairColdsprayContact::init_style()
{
  if (force->newton_pair) error->all(FLERR, "pair_style coldspray/contact requires `newton off`");
  if (!atom->contact_radius_flag || !atom->molecule_flag)
    error->all(FLERR, "pair_style coldspray/contact requires `atom_style smd`");
  if (!comm->ghost_velocity)
    error->all(FLERR, "pair_style coldspray/contact requires `comm_modify vel yes`");
  auto fixes = modify->get_fix_by_style("^coldspray/integrate");
  fixint = fixes.empty() ? nullptr : dynamic_cast<FixColdsprayIntegrate *>(fixes[0]);
  tlsph = dynamic_cast<PairColdsprayTLSPH *>(force->pair_match("coldspray/tlsph", 1, 0));
  if (shearlimit && (!tlsph || !fixint))
    error->all(FLERR, "pair_style coldspray/contact shearlimit flow needs pair coldspray/tlsph and fix "
               "coldspray/integrate (the particles' flow stress); use shearlimit none");
  if (bond_kernel && !tlsph)
    error->all(FLERR, "pair_style coldspray/contact bondmeasure kernel needs pair coldspray/tlsph (its body "
               "partners); use bondmeasure particle");
  if (hertz && domain->dimension != 3)
    error->all(FLERR, "pair_style coldspray/contact law hertz is 3D only; use the default penalty law in 2D");
  bondany = 0;    // set again by init_one
  neighbor->add_request(this, spring ? NeighConst::REQ_SIZE | NeighConst::REQ_HISTORY : NeighConst::REQ_SIZE);
  if (spring && !fix_history) {
    Fix *fx = modify->replace_fix(std::string(HISTORY_ID) + "_DUMMY",
                                  fmt::format("{} all NEIGH_HISTORY {}", HISTORY_ID, HIST), 1);
    auto *h = static_cast<NeighHistoryView *>(fx);
    // the values fix NEIGH_HISTORY's constructor sets: a wheel whose class is laid out otherwise
    // is refused here, before its memory is read as this layout
    if (!fx || strcmp(fx->style, "NEIGH_HISTORY") != 0 || h->dnum != HIST || h->newton_pair != 0 ||
        h->pair != nullptr || h->firstflag != nullptr || h->firstvalue != nullptr)
      error->all(FLERR, "pair_style coldspray/contact tangential spring: fix NEIGH_HISTORY of this LAMMPS "
                 "is not laid out as in lammps 2025.7.22 (plugin/src/neigh_history_view.h); use tangential rate");
    h->pair = this;
    fix_history = h;
  }
  if (!spring && fix_history)
    error->all(FLERR, "pair_style coldspray/contact: tangential rate after spring needs a new pair_style command");
  nthreads = thread_count(comm->nthreads);
  cand_ncalls = -1;    // neighbour lists are rebuilt (and ncalls reset) after an init
  double rloc = 0.0;
  for (int i = 0; i < atom->nlocal; i++) rloc = std::max(rloc, atom->contact_radius[i]);
  MPI_Allreduce(&rloc, &maxrad, 1, MPI_DOUBLE, MPI_MAX, world);
}

double PairColdsprayContact::init_one(int i, int j)
{
  double **const coeffs[] = {Ec, mu, kfac, bstrain, bstrength, benergy};
  if (!setflag[i][j]) {    // pair_coeff J I given for I J: the table is symmetric
    if (!setflag[j][i]) error->all(FLERR, "pair coldspray/contact: coefficients for types {} {} are not set", i, j);
    for (double **c : coeffs) c[i][j] = c[j][i];
  }
  for (double **c : coeffs) c[j][i] = c[i][j];
  if (bstrain[i][j] >= 0.0) {
    bondany = 1;
    // a bonded pair must stay in the neighbour list until it is fully broken at r = l0 + uc
    return 2.0 * maxrad + 2.0 * benergy[i][j] / bstrength[i][j];
  }
  return 2.0 * maxrad;
}

namespace {
// Bilinear cohesive law per unit area at opening u > 0 with the largest opening um >= u:
// T (traction, tension positive), ks (secant stiffness, for the step limit), be (secant elastic
// energy), d (fracture work dissipated up to um: envelope area minus the secant triangle).
struct Cohesive {
  double T, ks, be, d;
};

double envelope(double um, double sc, double u0, double uc)
{
  if (um <= u0) return sc * um / u0;
  if (um >= uc) return 0.0;
  return sc * (uc - um) / (uc - u0);
}

double dissipated(double um, double sc, double u0, double uc)
{
  if (um <= u0) return 0.0;
  const double e = envelope(um, sc, u0, uc);
  const double area = 0.5 * sc * u0 + 0.5 * (sc + e) * (std::min(um, uc) - u0);
  return area - 0.5 * e * std::min(um, uc);
}

Cohesive cohesive(double u, double um, double sc, double u0, double uc)
{
  Cohesive c{0.0, sc / u0, 0.0, dissipated(um, sc, u0, uc)};
  if (um > u0) c.ks = um < uc ? envelope(um, sc, u0, uc) / um : 0.0;
  if (u > 0.0) {
    c.T = c.ks * u;
    c.be = 0.5 * c.ks * u * u;
  }
  return c;
}

// stable step of a spring of stiffness k between masses of reduced mass meff (Verlet: 2 / omega)
double verlet_limit(double meff, double k)
{
  return 2.0 * sqrt(meff / k);
}

int find_slot(const double *st, tagint partner)
{
  const int n = (int) st[ST_NBOND];
  for (int k = 0; k < n; k++)
    if ((tagint) st[ST_BOND0 + BOND_FIELDS * k] == partner) return k;
  return -1;
}

void remove_slot(double *st, int k)
{
  const int n = (int) st[ST_NBOND];
  for (int a = 0; a < BOND_FIELDS; a++)
    st[ST_BOND0 + BOND_FIELDS * k + a] = st[ST_BOND0 + BOND_FIELDS * (n - 1) + a];
  for (int a = 0; a < BOND_FIELDS; a++) st[ST_BOND0 + BOND_FIELDS * (n - 1) + a] = 0.0;
  st[ST_NBOND] = n - 1;
}

int add_slot(double *st, tagint partner, double rb)
{
  const int n = (int) st[ST_NBOND];
  if (n >= NBOND_SLOTS) return -1;
  st[ST_BOND0 + BOND_FIELDS * n] = (double) partner;
  st[ST_BOND0 + BOND_FIELDS * n + 1] = rb;
  st[ST_BOND0 + BOND_FIELDS * n + 2] = 0.0;
  st[ST_NBOND] = n + 1;
  return n;
}
}    // namespace

PairColdsprayContact::Normal PairColdsprayContact::normal_force(int ti, int tj, double rci, double rcj,
                                                                double delta, double area, double meff,
                                                                double &dtmin) const
{
  Normal c{0.0, 0.0, 0.0};
  if (delta <= 0.0) return c;
  const double l0 = rci + rcj;
  if (hertz) {
    const double rg = rci * rcj / l0;
    const double a = kfac[ti][tj] * Ec[ti][tj] * sqrt(rg * delta);
    c.fn = (4.0 / 3.0) * a * delta;
    c.k = 2.0 * a;
    c.ece = 0.4 * c.fn * delta;
  } else {
    c.k = kfac[ti][tj] * Ec[ti][tj] * area / l0;
    c.fn = c.k * delta;
    c.ece = 0.5 * c.k * delta * delta;
  }
  if (c.k > 0.0) dtmin = std::min(dtmin, verlet_limit(meff, c.k));
  return c;
}

PairColdsprayContact::Friction PairColdsprayContact::friction(int ti, int tj, const double *vi, const double *vj,
                                                              const double *n, double meff, double fn, double ftcap,
                                                              double kn, double dt, double *hist, bool advance,
                                                              double &dtmin) const
{
  Friction fr{{0.0, 0.0, 0.0}, 0.0, 0.0, 0.0, false};
  const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
  const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  double vt[3];
  for (int a = 0; a < 3; a++) vt[a] = vr[a] - vn * n[a];
  if (!hist) {
    // rate law: opposite the sliding velocity, capped at half of it removed per step
    const double vtm = sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    if (vtm > 0.0 && mu[ti][tj] > 0.0 && dt > 0.0 && fn > 0.0) {
      const double ft = std::min(std::min(mu[ti][tj] * fn, ftcap), 0.5 * meff * vtm / dt);
      for (int a = 0; a < 3; a++) fr.f[a] = -(ft * vt[a] / vtm);
      fr.pw = ft * vtm;
      fr.acts = ft > 0.0;
    }
    return fr;
  }
  const double es_old = hist[3];
  if (!(fn > 0.0) || !(mu[ti][tj] > 0.0) || !(kn > 0.0)) {    // no Coulomb limit: nothing can stick
    fr.des = -release(hist);
    fr.acts = fr.des != 0.0;
    return fr;
  }
  const double kt = ktratio * kn;
  dtmin = std::min(dtmin, 2.0 * sqrt(meff / kt));    // Verlet limit of the tangential spring
  double xi[3] = {hist[0], hist[1], hist[2]};
  if (advance) {
    // the displacement stored on the last step's tangent plane, turned into this one at its length
    // (the pair's rotation), then the relative tangential motion of the step, which is the drift's
    // (the force-time velocity is v(n+1/2))
    const double len2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
    if (len2 > 0.0) {
      const double xn = xi[0] * n[0] + xi[1] * n[1] + xi[2] * n[2];
      for (int a = 0; a < 3; a++) xi[a] -= xn * n[a];
      const double p2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
      const double sc = p2 > 0.0 ? sqrt(len2 / p2) : 0.0;
      for (int a = 0; a < 3; a++) xi[a] *= sc;
    }
    for (int a = 0; a < 3; a++) xi[a] += vt[a] * dt;
  }
  // slip limit: a trial force beyond min(mu F_n, tau_max A_c) slips, the spring keeps that / k_t
  const double x2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  const double xmax = std::min(mu[ti][tj] * fn, ftcap) / kt;
  if (x2 > xmax * xmax) {
    const double sc = xmax / sqrt(x2);
    for (int a = 0; a < 3; a++) xi[a] *= sc;
  }
  for (int a = 0; a < 3; a++) {
    fr.f[a] = -kt * xi[a];
    hist[a] = xi[a];
  }
  fr.es = 0.5 * kt * (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
  fr.des = fr.es - es_old;
  hist[3] = fr.es;
  fr.pw = -(fr.f[0] * vt[0] + fr.f[1] * vt[1] + fr.f[2] * vt[2]);
  fr.acts = true;
  return fr;
}

double PairColdsprayContact::shear_cap(int i, int j, double area) const
{
  if (!shearlimit) return HUGE_VAL;
  return std::min(tau_flow[i], tau_flow[j]) * area;
}

double PairColdsprayContact::release(double *hist)
{
  const double es = hist[3];
  for (int a = 0; a < HIST; a++) hist[a] = 0.0;
  return es;
}

double PairColdsprayContact::follow_touch(int &flag, double *hist, bool over)
{
  double es = 0.0;
  if (!over && flag) {
    es = release(hist);
    flag = 0;
  }
  if (over) flag = 1;
  return es;
}

// Plastic strain and free bond slots (bonding) and shear flow stress (shear limit) of every
// particle at the start of the contact pass, local and ghost, so that both ranks of a pair across
// a rank boundary take the same decision and the same cap.
void PairColdsprayContact::contact_snapshot(double **state)
{
  if (atom->nmax > nmax_bond) {
    nmax_bond = atom->nmax;
    memory->destroy(bond_ep);
    memory->destroy(bond_free);
    memory->destroy(tau_flow);
    memory->create(bond_ep, nmax_bond, "coldspray/contact:bond_ep");
    memory->create(bond_free, nmax_bond, "coldspray/contact:bond_free");
    tau_flow = nullptr;
  }
  // the shear limit's column only when it is on (a bonding run without it has the memory it had)
  if (shearlimit && !tau_flow) memory->create(tau_flow, nmax_bond, "coldspray/contact:tau_flow");
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    bond_ep[i] = bondany ? state[i][ST_EP] : 0.0;
    bond_free[i] = bondany ? NBOND_SLOTS - state[i][ST_NBOND] : 0.0;
    // von Mises: yield in pure shear at sigma_flow / sqrt(3)
    if (shearlimit) tau_flow[i] = tlsph->flow_stress(type[i], state[i]) / sqrt(3.0);
  }
  if (bondany && bond_kernel) {
    // kernel measure, owned particles: the first pass reads the strains the stress pass forwarded
    // to the ghosts, each further pass the previous pass's averages (forwarded here), so n passes
    // widen the average to about sqrt(n) x the kernel's own width
    std::vector<double> avg(nlocal);
    tlsph->kernel_average(atom->eff_plastic_strain, avg.data());
    std::copy(avg.begin(), avg.end(), bond_ep);
    for (int pass = 1; pass < bond_passes; pass++) {
      comm->forward_comm(this);
      tlsph->kernel_average(bond_ep, avg.data());
      std::copy(avg.begin(), avg.end(), bond_ep);
    }
  }
  comm->forward_comm(this);
}

int PairColdsprayContact::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  for (int ii = 0; ii < n; ii++) {
    buf[m++] = bond_ep[list[ii]];
    buf[m++] = bond_free[list[ii]];
    if (shearlimit) buf[m++] = tau_flow[list[ii]];
  }
  return m;
}

void PairColdsprayContact::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    bond_ep[i] = buf[m++];
    bond_free[i] = buf[m++];
    if (shearlimit) tau_flow[i] = buf[m++];
  }
}

double PairColdsprayContact::memory_usage()
{
  return (tau_flow ? 3.0 : 2.0) * nmax_bond * sizeof(double);
}

void PairColdsprayContact::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  double **x = atom->x, **f = atom->f, **vest = atom->v;
  double *rc = atom->contact_radius, *rmass = atom->rmass;
  tagint *molecule = atom->molecule;
  tagint *tag = atom->tag;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const bool advance = !update->setupflag;
  const double dt = update->dt;
  double **state = fixint ? fixint->state : nullptr;
  if (bondany && !state)
    error->all(FLERR, "pair coldspray/contact: bonding needs fix coldspray/integrate (it keeps the bonds)");
  // the fix's init adds the slots whenever this pair's init found a bonding type pair (and a
  // `run ... pre no` re-runs neither): a guard against an ordering this plugin did not expect
  if (bondany && !fixint->bond_columns())
    error->all(FLERR, "pair coldspray/contact: bonding is on but fix coldspray/integrate has no bond "
               "slots; run with `pre yes` so that the fix's init adds them");
  // the per-step sums start from zero; the threaded pass (no bonding) zeroes each particle's
  // on its thread, as it gathers them
  const bool threaded = nthreads > 1 && !bondany;
  if (state && !threaded)
    for (int i = 0; i < nlocal; i++) {
      state[i][ST_CE] = 0.0;
      state[i][ST_BE] = 0.0;
      state[i][ST_NCONT] = 0.0;
    }
  if (bondany || shearlimit) contact_snapshot(state);
  dtcfl = std::numeric_limits<double>::max();

  const int inum = list->inum;
  int *ilist = list->ilist;
  // Only pairs of different bodies interact, about 1 in 8 list entries: keep them, in list order
  // (same force sums), until the next neighbour-list build instead of scanning the list each step.
  if (update->setupflag || cand_ncalls != neighbor->ncalls || (int) cstart.size() != inum + 1) {
    int *numneigh = list->numneigh, **firstneigh = list->firstneigh;
    cstart.assign(inum + 1, 0);
    cj.clear();
    cjj.clear();
    auto rows = [&](int lo, int hi, std::vector<int> &out, std::vector<int> &outjj) {
    for (int ii = lo; ii < hi; ii++) {
      const int i = ilist[ii];
      cstart[ii] = (int) out.size();
      int *jlist = firstneigh[i];
      for (int jj = 0; jj < numneigh[i]; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        if (molecule[i] != molecule[j]) {
          out.push_back(j);
          outjj.push_back(jj);
        }
      }
    }
    };
    if (nthreads > 1) {
      // one block of consecutive rows per thread, joined in block order: the one-thread list
      const int nb = nthreads;
      std::vector<std::vector<int>> part(nb), partjj(nb);
      std::vector<size_t> off(nb + 1, 0);
#pragma omp parallel for num_threads(nthreads) schedule(static, 1)
      for (int b = 0; b < nb; b++)
        rows((int) ((long) inum * b / nb), (int) ((long) inum * (b + 1) / nb), part[b], partjj[b]);
      for (int b = 0; b < nb; b++) off[b + 1] = off[b] + part[b].size();
      cj.resize(off[nb]);
      cjj.resize(off[nb]);
      for (int b = 0; b < nb; b++) {
        std::copy(part[b].begin(), part[b].end(), cj.begin() + off[b]);
        std::copy(partjj[b].begin(), partjj[b].end(), cjj.begin() + off[b]);
        for (int ii = (int) ((long) inum * b / nb); ii < (int) ((long) inum * (b + 1) / nb); ii++) cstart[ii] += (int) off[b];
      }
    } else
      rows(0, inum, cj, cjj);
    cstart[inum] = (int) cj.size();
    cand_ncalls = neighbor->ncalls;
    if (threaded) build_contact_gather();
  }
  if (threaded) {
    compute_threaded(state, advance);
    return;
  }
  int **touch = spring ? fix_history->firstflag : nullptr;
  double **hvalue = spring ? fix_history->firstvalue : nullptr;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    for (int jj = cstart[ii]; jj < cstart[ii + 1]; jj++) {
      const int j = cj[jj];
      const double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const double l0 = rc[i] + rc[j];
      const int ti = type[i], tj = type[j];
      // the pair's tangential-spring history (spring law); a pair out of overlap has none
      double *hist = spring ? &hvalue[i][HIST * cjj[jj]] : nullptr;
      if (spring) {
        // a pair that came apart in this step: its spring energy goes to ALLFD (it slips off at
        // mu F_n -> 0)
        const double es = follow_touch(touch[i][cjj[jj]], hist, r2 < l0 * l0 && r2 > 0.0);
        if (state && es != 0.0) {
          fixint->adjust_friction(i, 0.5 * es);
          if (j < nlocal) fixint->adjust_friction(j, 0.5 * es);
        }
      }
      // bond slots of this pair (the same bond is kept in both particles' state)
      int si = -1, sj = -1;
      if (bondany && state[i][ST_NBOND] > 0.0) si = find_slot(state[i], tag[j]);
      if (bondany && j < nlocal && state[j][ST_NBOND] > 0.0) sj = find_slot(state[j], tag[i]);
      if ((r2 >= l0 * l0 && si < 0) || r2 <= 0.0) continue;
      const double r = sqrt(r2);
      const double n[3] = {d[0] / r, d[1] / r, d[2] / r};
      const double delta = l0 - r;
      const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      const double area = (dim == 2) ? l0 : l0 * l0;
      const Normal nc = normal_force(ti, tj, rc[i], rc[j], delta, area, meff, dtcfl);
      const double fn = nc.fn, ece = nc.ece;

      // ---- bonding: form (fresh-metal criterion), then the cohesive law on the opening ----
      double fcoh = 0.0, ebe = 0.0, ebd = 0.0;    // attractive force, bond energy, new fracture work
      if (bondany && bstrain[ti][tj] >= 0.0) {
        if (si < 0 && delta > 0.0 && bond_ep[i] >= bstrain[ti][tj] && bond_ep[j] >= bstrain[ti][tj] &&
            bond_free[i] > 0.0 && bond_free[j] > 0.0) {
          si = add_slot(state[i], tag[j], r);
          if (j < nlocal) sj = add_slot(state[j], tag[i], r);
          if (si < 0 || (j < nlocal && sj < 0)) {
            // a particle gained more bonds in this step than it had free slots: undo
            if (si >= 0) remove_slot(state[i], si);
            if (sj >= 0) remove_slot(state[j], sj);
            si = sj = -1;
            noverflow++;
          } else
            nformed++;
        }
        if (si >= 0) {
          const double sc = bstrength[ti][tj];
          const double uc = 2.0 * benergy[ti][tj] / sc;
          const double kc = kfac[ti][tj] * Ec[ti][tj] / l0;    // per unit area, as stiff as the penalty
          const double u0 = std::min(sc / kc, 0.5 * uc);
          double *bi = &state[i][ST_BOND0 + BOND_FIELDS * si];
          const double u = -delta;    // opening beyond touching
          const double um_old = bi[2];
          const double um = std::max(um_old, u);
          const Cohesive c = cohesive(u, um, sc, u0, uc);
          fcoh = c.T * area;
          ebe = c.be * area;
          ebd = (c.d - dissipated(um_old, sc, u0, uc)) * area;
          if (u > 0.0 && c.ks > 0.0) dtcfl = std::min(dtcfl, verlet_limit(meff, c.ks * area));
          if (um >= uc) {    // fully separated: the bond is gone, its fracture work G_c A is booked
            remove_slot(state[i], si);
            if (sj >= 0) remove_slot(state[j], sj);
            nbroken++;
          } else {
            bi[2] = um;
            if (sj >= 0) state[j][ST_BOND0 + BOND_FIELDS * sj + 2] = um;
          }
        }
      }
      if (delta <= 0.0 && fcoh == 0.0 && ebe == 0.0 && ebd == 0.0) {
        // bonded pair exactly at or beyond touching with no traction: nothing more to do
        if (state && si >= 0) {
          state[i][ST_NCONT] += 1.0;
          if (j < nlocal) state[j][ST_NCONT] += 1.0;
        }
        continue;
      }

      // (a bonded pair out of overlap has fn = 0: no Coulomb limit, its spring was released above)
      const Friction fr = friction(ti, tj, vest[i], vest[j], n, meff, fn, shear_cap(i, j, area), nc.k, dt, hist,
                                   advance, dtcfl);
      double fi[3];
      for (int a = 0; a < 3; a++) fi[a] = (fcoh - fn) * n[a] + fr.f[a];
      for (int a = 0; a < 3; a++) f[i][a] += fi[a];
      if (j < nlocal)
        for (int a = 0; a < 3; a++) f[j][a] -= fi[a];

      if (eflag_global) eng_vdwl += ((j < nlocal) ? 1.0 : 0.5) * (ece + fr.es + ebe);
      if (state) {
        // friction work: booked exactly by fix coldspray/integrate in its kicks (it heats the
        // particles there); here the friction force on each particle and the power the pair's
        // friction takes from them at the force-time velocity, half to each. Spring law: of that
        // work, what the spring holds now is contact elastic energy (ALLCE), so its change is
        // taken off ALLFD, which keeps the slip dissipation only
        if (advance && fr.acts) {
          const double pfd = 0.5 * fr.pw;
          double *ci = &fixint->chan[i][CH_FD * CHAN_STRIDE];
          for (int a = 0; a < 3; a++) ci[a] += fr.f[a];
          ci[3] += pfd;
          if (j < nlocal) {
            double *cj2 = &fixint->chan[j][CH_FD * CHAN_STRIDE];
            for (int a = 0; a < 3; a++) cj2[a] -= fr.f[a];
            cj2[3] += pfd;
          }
        }
        if (fr.des != 0.0) {
          fixint->adjust_friction(i, -0.5 * fr.des);
          if (j < nlocal) fixint->adjust_friction(j, -0.5 * fr.des);
        }
        state[i][ST_CE] += 0.5 * (ece + fr.es);
        state[i][ST_BE] += 0.5 * ebe;
        state[i][ST_BD] += 0.5 * ebd;
        state[i][ST_NCONT] += 1.0;
        if (j < nlocal) {
          state[j][ST_CE] += 0.5 * (ece + fr.es);
          state[j][ST_BE] += 0.5 * ebe;
          state[j][ST_BD] += 0.5 * ebd;
          state[j][ST_NCONT] += 1.0;
        }
      }
    }
  }
  if (noverflow && !overflow_warned && comm->me == 0) {
    error->warning(FLERR, "pair coldspray/contact: a particle had no free bond slot ({} per particle); "
                   "some bonds were not formed", NBOND_SLOTS);
    overflow_warned = 1;
  }
}

// Candidates of each owned particle (as list owner or as partner j), ascending: a counting sort
// over the candidates, visited in ascending order.
void PairColdsprayContact::build_contact_gather()
{
  const int nlocal = atom->nlocal;
  const int inum = list->inum;
  int *ilist = list->ilist;
  const int nc = (int) cj.size();
  cowner.resize(nc);
  for (int ii = 0; ii < inum; ii++)
    for (int c = cstart[ii]; c < cstart[ii + 1]; c++) cowner[c] = ilist[ii];
  cgstart.assign(nlocal + 1, 0);
  for (int c = 0; c < nc; c++) {
    cgstart[cowner[c] + 1]++;
    if (cj[c] < nlocal) cgstart[cj[c] + 1]++;
  }
  for (int i = 0; i < nlocal; i++) cgstart[i + 1] += cgstart[i];
  cgentry.resize(cgstart[nlocal]);
  std::vector<int> next(cgstart.begin(), cgstart.end() - 1);
  for (int c = 0; c < nc; c++) {
    cgentry[next[cowner[c]]++] = c;
    if (cj[c] < nlocal) cgentry[next[cj[c]]++] = c;
  }
}

// The contact pass without bonding on several threads: the serial loop of compute() with its
// scatter split into a per-candidate pass and a per-particle gather in candidate order, so
// forces, energy channels, temperatures and the global energy are bit-identical to one thread.
void PairColdsprayContact::compute_threaded(double **state, bool advance)
{
  double **x = atom->x, **f = atom->f, **vest = atom->v;
  double *rc = atom->contact_radius, *rmass = atom->rmass;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const double dt = update->dt;
  const int inum = list->inum;
  int *ilist = list->ilist;
  // per candidate: force on i (3), its friction part (3), the friction power (half of the pair's,
  // at the force-time velocity), the contact energy, touching (1) or not (0), the spring law's
  // change of stored energy (taken off ALLFD, as in compute())
  constexpr int NB = 10;
  cbuf.resize(NB * cj.size());
  double *buf = cbuf.data();
  double dtlow = dtcfl;
  // the spring law's history: each candidate has its own neighbour entry, written by its row's
  // thread only
  int **touch = spring ? fix_history->firstflag : nullptr;
  double **hvalue = spring ? fix_history->firstvalue : nullptr;

#pragma omp parallel for num_threads(nthreads) schedule(dynamic, 64) reduction(min : dtlow)
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    for (int jj = cstart[ii]; jj < cstart[ii + 1]; jj++) {
      const int j = cj[jj];
      double *b = &buf[NB * (size_t) jj];
      b[8] = 0.0;    // not touching: nothing to add
      b[9] = 0.0;
      const double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const double l0 = rc[i] + rc[j];
      const int ti = type[i], tj = type[j];
      double *hist = spring ? &hvalue[i][HIST * cjj[jj]] : nullptr;
      // came apart: the spring energy goes to ALLFD
      if (spring) b[9] = -follow_touch(touch[i][cjj[jj]], hist, r2 < l0 * l0 && r2 > 0.0);
      if (r2 >= l0 * l0 || r2 <= 0.0) continue;
      const double r = sqrt(r2);
      const double n[3] = {d[0] / r, d[1] / r, d[2] / r};
      const double delta = l0 - r;
      if (delta <= 0.0) continue;
      const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      const double area = (dim == 2) ? l0 : l0 * l0;
      const Normal nc = normal_force(ti, tj, rc[i], rc[j], delta, area, meff, dtlow);
      const Friction fr = friction(ti, tj, vest[i], vest[j], n, meff, nc.fn, shear_cap(i, j, area), nc.k, dt,
                                   hist, advance, dtlow);
      // (0.0 - fn): the one-thread expression with no cohesive force, so the same bits
      for (int a = 0; a < 3; a++) b[a] = (0.0 - nc.fn) * n[a] + fr.f[a];
      // friction work: booked exactly by fix coldspray/integrate in its kicks (as in compute())
      const bool fric = advance && fr.acts;
      for (int a = 0; a < 3; a++) b[3 + a] = fric ? fr.f[a] : 0.0;
      b[6] = fric ? 0.5 * fr.pw : 0.0;
      b[7] = nc.ece + fr.es;
      b[8] = 1.0;
      b[9] = fr.des;
    }
  }
  dtcfl = dtlow;

#pragma omp parallel for num_threads(nthreads) schedule(static)
  for (int i = 0; i < nlocal; i++) {
    if (state) {
      state[i][ST_CE] = 0.0;
      state[i][ST_BE] = 0.0;
      state[i][ST_NCONT] = 0.0;
    }
    for (int g = cgstart[i]; g < cgstart[i + 1]; g++) {
      const int c = cgentry[g];
      const double *b = &buf[NB * (size_t) c];
      if (state && b[9] != 0.0) fixint->adjust_friction(i, -0.5 * b[9]);
      if (b[8] == 0.0) continue;
      const double sgn = (cowner[c] == i) ? 1.0 : -1.0;
      for (int a = 0; a < 3; a++) f[i][a] += sgn * b[a];
      if (state) {
        if (b[6] != 0.0) {
          double *ci = &fixint->chan[i][CH_FD * CHAN_STRIDE];
          for (int a = 0; a < 3; a++) ci[a] += sgn * b[3 + a];
          ci[3] += b[6];
        }
        state[i][ST_CE] += 0.5 * b[7];
        state[i][ST_BE] += 0.5 * 0.0;
        state[i][ST_BD] += 0.5 * 0.0;
        state[i][ST_NCONT] += 1.0;
      }
    }
  }
  if (eflag_global)
    for (int c = 0; c < (int) cj.size(); c++)
      if (buf[NB * (size_t) c + 8] != 0.0) eng_vdwl += ((cj[c] < nlocal) ? 1.0 : 0.5) * (buf[NB * (size_t) c + 7] + 0.0);
}
