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

 protected:
  double **Ec, **mu, **kfac;    // per type pair: stiffness modulus, friction coefficient, scale
  double mu_default, kfac_default, maxrad, dtcfl;
  int hertz;    // 0: linear penalty (default), 1: Hertz law (3D only)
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
    double vt[3], vtm, ft;    // tangential velocity of i relative to j [m/s], its magnitude, |F_t| [N]
    // friction force component a on i is minus this [N]
    double along(int a) const { return vtm > 0.0 ? ft * vt[a] / vtm : 0.0; }
    bool acts() const { return vtm > 0.0 && ft > 0.0; }
  };
  // regularised Coulomb friction: |F_t| = mu F_n, at most what stops the pair's sliding in two steps
  Friction friction(int ti, int tj, const double *vi, const double *vj, const double *n, double meff,
                    double fn, double dt) const;
  // pairs of different bodies in the neighbour list: partners of ilist[ii] are cj[cstart[ii] ..
  // cstart[ii+1]), valid while neighbor->ncalls == cand_ncalls
  std::vector<int> cstart, cj;
  bigint cand_ncalls = -1;
  // OpenMP threads (no bonding only: bonds change both particles' slots in list order): each
  // candidate's terms once into cbuf, then each owned particle adds its candidates in ascending
  // order, as the one-thread scatter does (bit-identical sums). cowner: list owner of candidate c;
  // cgentry[cgstart[i] .. cgstart[i+1]): candidates of owned particle i, ascending.
  int nthreads = 1;
  std::vector<int> cowner, cgstart, cgentry;
  std::vector<double> cbuf;    // per candidate: force on the owner (3), ALLCE, ALLFD shares, touching (0/1)
  void build_contact_gather();
  void compute_threaded(double **state, bool advance);

  // ---- interface bonding (cohesive traction-separation law of bonded pairs) ----
  double **bstrain, **bstrength, **benergy;    // per type pair: eps_b (< 0: no bonding), sigma_c [Pa], G_c [J/m^2]
  int bondany;                                 // 1 if some type pair bonds
  int nmax_bond;
  double *bond_ep, *bond_free;                 // per atom incl. ghosts: plastic strain, free slots (this step)
  bigint nformed, nbroken, noverflow;          // counters on this rank
  int overflow_warned;
  void bond_snapshot(double **state);
};

}    // namespace LAMMPS_NS

#endif
