// SPDX-License-Identifier: GPL-2.0-or-later
// Penalty contact between different bodies (molecule IDs) with regularised Coulomb friction.
#ifndef COLDSPRAY_PAIR_CONTACT_H
#define COLDSPRAY_PAIR_CONTACT_H

#include "pair.h"

#include <vector>

namespace LAMMPS_NS {

class PairColdsprayContact : public Pair {
 public:
  PairColdsprayContact(class LAMMPS *);
  ~PairColdsprayContact() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double dt_estimate() const { return dtcfl; }
  bool bonding() const { return bondany != 0; }    // some type pair bonds (known after init_one)
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;
  // history of a spring-law pair as the other particle sees it: the displacement of j relative to
  // i is minus that of i relative to j, the stored energy is the same
  void transfer_history(double *source, double *target, int, int) override;

 protected:
  double **Ec, **mu, **kfac;    // per type pair: stiffness modulus, friction coefficient, scale
  double mu_default, kfac_default, maxrad, dtcfl;
  int hertz;    // 0: linear penalty (default), 1: Hertz law (3D only)
  // tangential law: 1 spring (Cundall-Strack stick spring with a Coulomb slip limit, per-pair
  // history in fix NEIGH_HISTORY), 0 rate (the slip-rate cap m_eff |v_t| / (2 dt))
  int spring;
  double ktratio;    // tangential spring stiffness / normal contact stiffness of the pair
  // 1 (`shearlimit flow`): the friction force of a pair is at most tau_max A_c, tau_max the softer
  // particle's current JC flow stress / sqrt(3) (von Mises shear yield), A_c the penalty law's
  // area; 0 (`shearlimit none`, default): Coulomb only
  int shearlimit;
  int bond_kernel;    // 1 (`bondmeasure kernel`): the bonding criterion reads kernel-averaged plastic strain
  int bond_passes;    // `bondpasses`: times the kernel average is applied (1: once)
  class PairColdsprayTLSPH *tlsph;
  // per-pair history of the spring law, HIST values per neighbour entry: the tangential elastic
  // displacement of i relative to j [m] (3) and the spring energy booked for it [J]
  static constexpr int HIST = 4;
  class NeighHistoryView *fix_history;
  static constexpr const char *HISTORY_ID = "COLDSPRAY_CONTACT_HISTORY";
  class FixColdsprayIntegrate *fixint;
  void allocate();
  // The contact law of one touching pair, shared by the one-thread and the threaded pass (the same
  // expressions, so the same bits). SI units; in 2D forces and energies are per metre of thickness.
  struct Normal {
    double fn, k, ece;    // normal force [N], stiffness dF/d(delta) [N/m], elastic energy [J] (ALLCE)
  };
  // the penalty or Hertz law at overlap delta [m] (zero for delta <= 0); lowers dtmin [s] to the
  // Verlet limit of the contact spring
  Normal normal_force(int ti, int tj, double rci, double rcj, double delta, double area, double meff,
                      double &dtmin) const;
  struct Friction {
    double f[3];    // friction force on i [N] (on j: minus it)
    double pw;      // power the pair's friction takes from the particles at the force-time velocity,
                    // -f.(v_i - v_j) [W]: booked (as ALLFD) by fix coldspray/integrate in its kicks
    double es;      // spring law: elastic energy of the tangential spring after this step [J] (ALLCE)
    double des;     // spring law: its change in this call [J], taken off ALLFD (the stored part)
    bool acts;      // a force or a stored energy to book
  };
  // Coulomb friction with a shear cap: the slip limit is fslip = min(mu F_n, ftcap) [N] (ftcap:
  // tau_max A_c of the pair, +inf without the shear limit). rate law (hist null): |F_t| = fslip,
  // at most what stops the pair's sliding in two steps. spring law: hist holds the pair's elastic
  // tangential displacement xi, turned into the current tangent plane and advanced by v_t dt
  // (advance), F_t = -k_t xi with k_t = ktratio x kn, and xi scaled back to fslip / k_t when the
  // pair slips; lowers dtmin [s] to the Verlet limit of the tangential spring
  Friction friction(int ti, int tj, const double *vi, const double *vj, const double *n, double meff,
                    double fn, double ftcap, double kn, double dt, double *hist, bool advance,
                    double &dtmin) const;
  // the shear cap tau_max A_c [N] of the pair i j (ghosts too) of contact area A_c [m^2]
  double shear_cap(int i, int j, double area) const;
  // a spring-law pair that no longer touches: its history is cleared, the stored energy released
  static double release(double *hist);
  // the pair's touch flag follows its overlap; returns the energy release() gave back when the
  // pair came apart in this step (0 otherwise)
  static double follow_touch(int &flag, double *hist, bool over);
  // pairs of different bodies in the neighbour list: partners of ilist[ii] are cj[cstart[ii] ..
  // cstart[ii+1]), valid while neighbor->ncalls == cand_ncalls; cjj: each candidate's entry in its
  // neighbour-list row (where fix NEIGH_HISTORY keeps the pair's history)
  std::vector<int> cstart, cj, cjj;
  bigint cand_ncalls = -1;
  // OpenMP threads (no bonding only: bonds change both particles' slots in list order): each
  // candidate's terms once into cbuf, then each owned particle adds its candidates in ascending
  // order, as the one-thread scatter does (bit-identical sums). cowner: list owner of candidate c;
  // cgentry[cgstart[i] .. cgstart[i+1]): candidates of owned particle i, ascending.
  int nthreads = 1;
  std::vector<int> cowner, cgstart, cgentry;
  std::vector<double> cbuf;    // per candidate: force on the owner (3), ALLCE, ALLFD shares, touching (0/1), stored-energy change
  void build_contact_gather();
  void compute_threaded(double **state, bool advance);

  // ---- interface bonding (cohesive traction-separation law of bonded pairs) ----
  double **bstrain, **bstrength, **benergy;    // per type pair: eps_b (< 0: no bonding), sigma_c [Pa], G_c [J/m^2]
  int bondany;                                 // 1 if some type pair bonds
  int nmax_bond;
  double *bond_ep, *bond_free;                 // per atom incl. ghosts: plastic strain, free slots (this step)
  double *tau_flow;                            // per atom incl. ghosts: shear flow stress sigma_flow / sqrt(3) [Pa]
  bigint nformed, nbroken, noverflow;          // counters on this rank
  int overflow_warned;
  // per atom incl. ghosts at the start of the pass: plastic strain and free slots (bonding), shear
  // flow stress (shear limit)
  void contact_snapshot(double **state);
};

}    // namespace LAMMPS_NS

#endif
