// SPDX-License-Identifier: GPL-2.0-or-later
// Total-Lagrangian SPH for solids with Johnson-Cook strength (thermal softening, instantaneous
// rate), Mie-Grueneisen Us-Up EOS, Johnson-Cook damage, artificial viscosity and hourglass
// control, booking every energy channel per particle.
#ifndef COLDSPRAY_PAIR_TLSPH_H
#define COLDSPRAY_PAIR_TLSPH_H

#include "coldspray_state.h"
#include "material_models.h"
#include "atom.h"
#include "domain.h"
#include "error.h"
#include "pair.h"

#include <cmath>
#include <vector>

namespace coldspray {
// Wendland C2 kernel (Wendland 1995), support h; normalisation 7/(pi h^2) in 2D and
// 21/(2 pi h^3) in 3D (Dehnen & Aly 2012, Table 1).
static inline double wendland_norm(double h, int dim)
{
  return (dim == 2) ? 7.0 / (M_PI * h * h) : 21.0 / (2.0 * M_PI * h * h * h);
}
static inline void wendland(double r, double h, int dim, double &w, double &dwdr)
{
  const double q = r / h;
  if (q >= 1.0) {
    w = dwdr = 0.0;
    return;
  }
  const double a = 1.0 - q, a3 = a * a * a;
  const double c = wendland_norm(h, dim);
  w = c * a3 * a * (1.0 + 4.0 * q);
  dwdr = -20.0 * c * q * a3 / h;
}
}    // namespace coldspray

namespace LAMMPS_NS {

class PairColdsprayTLSPH : public Pair {
 public:
  struct Material {
    int set = 0;
    double rho0 = 0, E = 0, nu = 0, cp = 0, G = 0, K = 0;
    double q1 = 1.0, q2 = 0.0, hg = 10.0;
    double bv1 = 0.06, bv2 = 1.2;    // volumetric (bulk) viscosity, linear and quadratic (Abaqus defaults)
    double hgv = 1.0;    // dissipative viscous hourglass control in plastic pairs, x rho c
    int jc = 0;
    double A = 0, B = 0, n = 1, C = 0, epdot0 = 1, m = 1, Ttrans = 298.0, Tmelt = 1.0e30;
    double T0 = -1.0, beta = 0.9;
    int eos = 0;
    double c0 = 0, s = 0, gamma0 = 0;
    int dmg = 0;
    double d1 = 0, d2 = 0, d3 = 0, d4 = 0, d5 = 0;
    double dcut = -1.0 / 3.0;    // triaxiality below which JC damage does not grow
    double cwave = 0;    // longitudinal wave speed for the CFL estimate
    double kappa = 0;    // thermal conductivity [W/(m K)]; 0: no heat conduction (adiabatic)
  };

  PairColdsprayTLSPH(class LAMMPS *);
  ~PairColdsprayTLSPH() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;
  void *extract(const char *, int &) override;

  // frees the partner cache and the per-row work arrays, which nothing reads between runs (every
  // run's set-up rebuilds them): fix coldspray/integrate calls it at the end of each run
  void release_run_memory();
  double dt_estimate() const { return dtcfl; }
  // the stability bound of the particles' own strain operator [s], already with its margin: fix
  // coldspray/integrate takes it as it is, not times its safety factor (see constitutive_update)
  double dt_stability() const { return dtstab; }
  bool reference_update_pending() const { return update_pending != 0; }
  int reference_updates() const { return nupdates; }
  double initial_support() const { return maxrad0; }
  // specific heat of a type [J/(kg K)] for the friction heat booked by coldspray/contact; 0 when the
  // particle has no temperature (no cp) or friction heating is off
  bool viscous_heating() const { return visc_heat != 0; }
  // current Johnson-Cook flow stress of a particle of type itype with state row st [Pa]: at its
  // plastic strain, last plastic strain rate and temperature; 0 once failed (its deviatoric
  // stress is zero), +inf for a type without JC strength (elastic: no flow limit)
  double flow_stress(int itype, const double *st) const
  {
    if (itype >= (int) mat.size() || !mat[itype].set || !mat[itype].jc) return HUGE_VAL;
    const Material &M = mat[itype];
    if (st[coldspray::ST_DAMAGE] >= 1.0) return 0.0;
    const coldspray::JCStrength jp{M.A, M.B, M.n, M.C, M.epdot0, M.m, M.Ttrans, M.Tmelt};
    const double T = st[coldspray::ST_TEMP] < 0.0 ? M.T0 : st[coldspray::ST_TEMP];
    return coldspray::jc_flow_stress(jp, st[coldspray::ST_EP], st[coldspray::ST_EPDOT], T);
  }
  // Kernel (Shepard) average of a per-particle field `in` (owned and ghost values) of each owned
  // particle of this style over itself and its body partners, into out (owned): the SPH estimate
  // of the field at the particle, for the bonding criterion of coldspray/contact (`bondmeasure
  // kernel`: the plastic strain). Valid after this style's compute in the step (partners current).
  void kernel_average(const double *in, double *out) const;
  void nonlocal_damage(double **state);
  double friction_heat_capacity(int itype) const
  {
    return (friction_heat && itype < (int) mat.size() && mat[itype].set) ? mat[itype].cp : 0.0;
  }

 protected:
  std::vector<Material> mat;
  double cfl_visc;            // weight of q1 in the CFL estimate (Monaghan 1992: 1.2)
  double refupdate_strain;    // update reference when max |F - I| exceeds this (0 = never)
  int update_pending;
  int nmax, nmax_lcur;
  double **Fdef, **Mfor;      // deformation gradient, P*B^T (ghosts via forward comm)
  double **Bmat;              // owned only
  double **Fdot;              // owned; ghosts via forward comm (viscous hourglass)
  double **Lcur;              // velocity gradient Fdot F^-1 (ghosts too): hourglass rate in the current frame;
                              // allocated (nmax_lcur rows) only with hgframe current
  double *valid;              // 1: supported particle with a usable F; 0: detached (ghosts too)
  double *hgrate;             // viscous hourglass damping rate bound [1/s] (ghosts too)
  double *qmises;             // von Mises stress of the step [Pa] (ghosts too): flow-stress bound of hgflow
  double *hgstiff;            // sqrt(G_ep / G) of a yielding particle, 1 otherwise (ghosts too): hgstiffness tangent
  double dtcfl, maxrad;
  double dtstab;              // smallest stability bound of the particles' strain operators, with its margin [s]
  // per owned particle, set at each shape rebuild: the largest change of F_i per unit displacement
  // of one particle of its support, |s_i| + max_j V_j |B_i^T g_ij| with s_i = B_i^T sum_j V_j g_ij
  // (the particle's own displacement) [1/m]; 0.35 / spacing inside a 2D body, 1.7 at an edge, up to 10 / spacing
  // at an edge with few partners and an ill-conditioned B. 0 for a detached particle.
  std::vector<double> opwave;
  double maxrad0;             // largest kernel support radius at the first run [m]
  double support_growth;      // cap on support growth at reference updates, x maxrad0 (1: fixed)
  int comm_mode;              // 0: F, M, damage, valid, hgrate, Fdot, plastic strain; 1: F only;
                              // 2: conduction fields; 3: damage increments (dmgpasses)
  class FixColdsprayIntegrate *fixint;
  int nupdates;
  // extract() "partner_builds": partner-cache builds of this instance on this rank (each set-up,
  // neighbour-list build and reference update) [1]; "run_memory": memory_usage() now [bytes], 0
  // between runs. For tests of the release and the rebuild (lammps.extract_pair in Python).
  double partner_builds = 0.0;
  double run_memory = 0.0;

  // Body partners of each owned particle, cached at every neighbour-list build (and after a
  // reference update) from the partner tags that fix coldspray/integrate keeps per atom: the
  // reference-configuration data do not change in between. The tags are recorded from the
  // neighbour list where the reference is set (first set-up, reference update), so a partner
  // stays one however far it moves; the list itself need only hold the support + a small skin.
  // 40 bytes an entry: X = x0_j - x0_i, |X|^2 and the kernel slope are recomputed where they are
  // used (ref_vector, R2_of, kernel_of), in the expressions of the build, so they have the bits
  // they had when stored (80 bytes an entry at first, 64 with X kept: issue 15 item 5,
  // docs/benchmarks.md "Memory").
  struct Partner {
    int j;
    double g[3];    // kernel gradient dW/dR X/R
    double w;       // kernel value at |X| (every force-pass entry reads it)
  };
  std::vector<Partner> partners;    // as many as there are entries (counted first), capacity at most 8/7 of them
  // X = x0_j - x0_i [m] of owner i and partner j, the minimum image in a periodic box: x0 changes
  // only at reference updates, which rebuild the cache, so this is the X the build saw. true: the
  // minimum image moved it
  bool ref_vector(int i, int j, double *X) const { return ref_vector(atom->x0, i, j, X); }
  // the same with atom->x0 passed in (a loop's local: three dependent loads less an entry)
  bool ref_vector(double *const *x0, int i, int j, double *X) const
  {
    X[0] = x0[j][0] - x0[i][0];
    X[1] = x0[j][1] - x0[i][1];
    X[2] = x0[j][2] - x0[i][2];
    return ref_wrap && ref_minimum_image(X);
  }
  bool ref_minimum_image(double *X) const;    // out of line: keeps ref_vector small enough to inline
  bool ref_periodic = false;    // some dimension is periodic (set by init_style)
  // ref_vector takes the minimum image: while partners are searched and the cache is built, in a
  // periodic box; then only if some entry of the cache needed it (a 2D deck's periodic z never does)
  bool ref_wrap = false;
  // |X|^2 [m^2], kernel value W [1/m^dim] and radial derivative dW/dR [1/m^(dim+1)] at |X| with
  // support h = r_i + r_j of owner i and partner j (radii change only at reference updates, which
  // rebuild the cache): the expressions build_partners stored them by
  static double R2_of(const double *X) { return X[0] * X[0] + X[1] * X[1] + X[2] * X[2]; }
  static void kernel_of(const double *X, double h, int dim, double &R2, double &w, double &dw)
  {
    R2 = R2_of(X);
    coldspray::wendland(sqrt(R2), h, dim, w, dw);
  }
  // Rows of the cache (set_rows at each build): the owned particles of a type this style acts
  // on, ascending. No neighbour list is requested: partners are kept by tag, and new ones are
  // searched in record_partner_tags.
  std::vector<int> rowlist;   // the passes copy it and its size to locals ilist, inum (as from a list)
  int rows_nlocal = -1;       // atom->nlocal when the rows were set
  std::vector<char> acts;     // (ntypes + 1)^2: 1 for a type pair this style acts on (init_one called)
  void set_rows();
  std::vector<int> pstart;    // partners of ilist[ii]: [pstart[ii], pstart[ii+1])
  bigint partners_ncalls;     // neighbor->ncalls when the cache was built
  bool shape_dirty;           // B (inverse shape matrix) must be recomputed from the cache
  int hg_viscous;             // plastic pairs: 0 elastic (Ganzenmueller), 1 capped viscous (old),
                              // 2 dissipative viscous (default: one-sided, no dt in it)
  int visc_pairwise;          // 1: Monaghan pairwise viscosity (q1, q2); 0: volumetric (bv1, bv2)
  int visc_heat;              // 1: artificial-viscosity work heats the particle (and feeds the EOS)
  int friction_heat;          // 1: the particle's share of the friction work (ALLFD) heats it
  int hg_current;             // 1: plastic pairs' hourglass rate (L x_ij - v_ij) in the current frame;
                              // 0: (Fdot X_ij - v_ij) against the reference (holds L (F X - x) too)
  double hg_flow;             // > 0: plastic pairs' hourglass traction saturates at hg_flow x (pair's von Mises
                              // stress), tau_eff = tau qc / (qc + tau); 0: off (linear viscous)
  int hg_damage;              // pair's damage factor of the hourglass control: 0 product (1 - D_i)(1 - D_j),
                              // 1 max 1 - max(D_i, D_j), 2 failed (1 unless an end has failed, as the stress)
  int hg_tangent;             // 1: plastic pairs' dissipative coefficient x mean sqrt(G_ep / G) of the two ends
  int dmg_passes;             // > 0: JC damage grows by the kernel average (this many passes) of the local
                              // increments, after the step's stress (dmgpasses); 0: local (default)
  std::vector<double> domega; // dmgpasses: the step's local damage increments, then their average (ghosts too)
  int ref_stretch;            // reference-update measure: 1 principal stretch of U (F = R U), 0 |F - I|
  int ref_per_body;           // 1: update only the bodies (molecule IDs) past the threshold; 0: all
  tagint maxmol;              // largest molecule ID
  std::vector<char> body_due;    // body (molecule ID) awaits a reference update
  std::vector<double> shapeA;    // per-owned-atom 3x3 sum of a shape rebuild (F's and Fdot's are taken in Fdef, Fdot)

  // OpenMP threads (plugin/README.md, "Threads"). With more than one thread every partner sum
  // takes its entries in ascending entry order, the order in which the one-thread scatter adds
  // them, so every sum is bit-identical for any thread count: the deformation and force passes
  // scatter in blocks of rows, one per thread (below); the hourglass-rate sum is gathered.
  // A particle's entries are its own list row (contiguous) and the entries of other rows that
  // name it as partner j ("side" entries, ascending): those before its row, the row, the rest.
  int nthreads;                   // threads of this rank's loops (OMP_NUM_THREADS at init)
  std::vector<int> gown;          // list row of owned particle i (-1: none)
  std::vector<int> gstart, gsplit, gentry;    // side entries of i: gentry[gstart[i] .. gstart[i+1]),
                                              // ascending, those before its row end at gsplit[i]
  std::vector<int> gowner;        // owner (list row's particle) of each side entry (same index as gentry)
  bool gather_dirty;              // the partner cache changed since the gather lists were built
  // Deformation and force passes on threads: the rows split into one block of consecutive rows per thread (about
  // as much work in each: build_gather). A thread scatters its block's entries to both particles as the one-thread
  // loop does, except "cross" entries, whose partner is an owned particle of another block: their
  // terms are computed first (xbuf) and the partner's thread adds them, those of earlier blocks
  // before its block's entries and those of later blocks after, so every sum keeps entry order.
  std::vector<int> rblock;        // rows of block b: [rblock[b], rblock[b+1])
  std::vector<int> pblock;        // block of owned particle i (-1: it has no row)
  std::vector<int> xlist, xown, xidx;    // cross entries, ascending, and their owners; xidx[kp]: kp's place in xlist (-1: not cross)
  std::vector<int> xbefore, xafter;    // side entries of i: gstart[i] .. xbefore[i] from earlier blocks, xafter[i] .. gstart[i+1] from later
  std::vector<double> xbuf;       // NPAIRBUF per cross entry
  void build_gather();
  // calls own(kp) for the entries of i's row and side(g) for its side entries, in entry order
  template <class Own, class Side> void in_entry_order(int i, Own &&own, Side &&side) const
  {
    for (int g = gstart[i]; g < gsplit[i]; g++) side(g);
    if (gown[i] >= 0)
      for (int kp = pstart[gown[i]]; kp < pstart[gown[i] + 1]; kp++) own(kp);
    for (int g = gsplit[i]; g < gstart[i + 1]; g++) side(g);
  }

  void allocate();
  void build_partners(bool rerecord = false);
  void record_partner_tags(bool rerecord);
  bigint lost_total;          // partner entries missing at the builds of this run, all ranks
  int lost_warned;
  double viscous_hg_coefficient(int i, int j, double w, double R2, bool capped = true) const;
  double tangent_shear_ratio(const Material &M, const double *st) const;
  void grow_work();
  void deformation_pass(double **state);
  void constitutive_update(double **state, bool advance);
  void previous_half_work(double **state, int i, double &ws, double &wq) const;
  std::vector<double> prevwork;    // per local particle at a reference update: previous_half_work on the old reference
  bool prev_stashed = false;
  void force_pass(double **state, bool advance);
  void reference_update(double **state);
  double reference_measure(int i) const;

  // Fourier heat conduction between body partners (pair_coldspray_tlsph_heat.cpp)
  static constexpr int COND_FIELDS = 10;    // per atom: temperature [K], kernel second moment (9)
  double *tcond;              // COND_FIELDS per owned atom and ghost for the conduction pass
  int nmax_cond;
  void heat_conduction(double **state, bool advance);
};

}    // namespace LAMMPS_NS

#endif
