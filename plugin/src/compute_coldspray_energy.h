// SPDX-License-Identifier: GPL-2.0-or-later
// Per-particle energy channels and state of the coldspray engine.
#ifndef COLDSPRAY_COMPUTE_ENERGY_H
#define COLDSPRAY_COMPUTE_ENERGY_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeColdsprayEnergy : public Compute {
 public:
  ComputeColdsprayEnergy(class LAMMPS *, int, char **);
  ~ComputeColdsprayEnergy() override;
  void init() override;
  void compute_peratom() override;
  void compute_vector() override;
  double memory_usage() override;

 private:
  int nmax;    // rows of out (>= nlocal at the last compute_peratom)
  double **out;
  class FixColdsprayIntegrate *fixint;
};

}    // namespace LAMMPS_NS

#endif
