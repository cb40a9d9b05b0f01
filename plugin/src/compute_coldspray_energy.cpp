// SPDX-License-Identifier: GPL-2.0-or-later
// compute ID group coldspray/energy
// Per-atom array, columns (1-based as c_ID[k]):
//   1 se  2 pd  3 vd  4 ae  5 fd  6 dmd  7 ce  8 wk  [J, or J per unit thickness in 2D]
//   9 temperature [K]  10 damage  11 plastic_strain  12 pressure [Pa]
//   13 von Mises equivalent stress q = sqrt(3/2 s:s) [Pa]  14 tw [J, or J/m]
//   15 instantaneous equivalent plastic strain rate [1/s] (the rate the JC law uses)
//   16 be (ALLBE: elastic energy of the particle's cohesive bonds)  17 bd (ALLBD: fracture work
//   of its bonds, dissipated) [J, or J/m]  18 bonds held now  19 contact pairs now (overlapping
//   or bonded other-body partners); bonded area fraction of a body = sum(18) / sum(19)
//   20 plastic strain gathered below the JC damage triaxiality cut-off (dcut), where D did not grow
//   21 JC damage the cut-off withheld (sum of dep / ep_f over those increments; D + this >= 1: the
//      particle would have failed without the cut-off)
// Column 1 (ALLSE) is the recoverable elastic energy of the current stress, V (s:s/4G + p^2/2K);
// column 14 (ALLTW) is the rest of the elastic stress work (integrated work minus ALLSE): mostly
// the work of the Grueneisen energy term, i.e. heat turned into thermal expansion. No Abaqus name.
// `compute reduce sum` over columns 1-8 and 14 gives ALLSE ALLPD ALLVD ALLAE ALLFD ALLDMD ALLCE
// ALLWK ALLTW;
// ETOTAL = ALLKE + ALLSE + ALLPD + ALLVD + ALLAE + ALLFD + ALLDMD + ALLCE + ALLTW + ALLBE + ALLBD
//          - ALLWK.
// Global vector (c_ID[1..13]), sums over the group: ALLKE ALLSE ALLPD ALLVD ALLAE ALLFD ALLDMD
// ALLCE ALLWK ETOTAL ALLTW ALLBE ALLBD.

#include "compute_coldspray_energy.h"

#include "coldspray_state.h"
#include "fix_coldspray_integrate.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;
using namespace coldspray;

static constexpr int NCOL = 21;
static constexpr int NVEC = 13;
static const int COLS[12] = {ST_SEREC, ST_PD, ST_VD, ST_AE, ST_FD, ST_DMD,
                             ST_CE, ST_WK, ST_TEMP, ST_DAMAGE, ST_EP, ST_PRESS};

ComputeColdsprayEnergy::ComputeColdsprayEnergy(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), out(nullptr), fixint(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute coldspray/energy takes no arguments: compute ID group coldspray/energy");
  peratom_flag = 1;
  size_peratom_cols = NCOL;
  vector_flag = 1;
  size_vector = NVEC;
  extvector = 1;
  vector = new double[NVEC];
}

ComputeColdsprayEnergy::~ComputeColdsprayEnergy()
{
  delete[] vector;
  memory->destroy(out);
}

void ComputeColdsprayEnergy::init()
{
  auto fixes = modify->get_fix_by_style("^coldspray/integrate");
  if (fixes.empty()) error->all(FLERR, "compute coldspray/energy needs fix coldspray/integrate");
  fixint = dynamic_cast<FixColdsprayIntegrate *>(fixes[0]);
}

void ComputeColdsprayEnergy::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  // rows for the owned atoms only (what compute reduce, dumps and atom-style variables read), not
  // atom->nmax (about 1.45 rows a particle at 34 000); 1/16 spare against reallocating each time
  // a rank gains a few atoms
  const int nlocal = atom->nlocal;
  if (!out || nlocal > nmax) {
    nmax = std::max(nlocal + nlocal / 16, 1);
    memory->destroy(out);
    memory->create(out, nmax, NCOL, "coldspray/energy:out");
    array_atom = out;
  }
  double **state = fixint->state;
  int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    const bool in = mask[i] & groupbit;
    for (int k = 0; k < 12; k++) out[i][k] = in ? state[i][COLS[k]] : 0.0;
    const double *s = &state[i][S_XX];
    const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2] +
        2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]);
    out[i][12] = in ? sqrt(1.5 * ss) : 0.0;
    out[i][13] = in ? state[i][ST_SE] - state[i][ST_SEREC] : 0.0;
    out[i][14] = in ? state[i][ST_EPDOT] : 0.0;
    out[i][15] = in ? state[i][ST_BE] : 0.0;
    out[i][16] = in ? state[i][ST_BD] : 0.0;
    out[i][17] = in ? state[i][ST_NBOND] : 0.0;
    out[i][18] = in ? state[i][ST_NCONT] : 0.0;
    out[i][19] = in ? state[i][ST_EPCUT] : 0.0;
    out[i][20] = in ? state[i][ST_DCUT] : 0.0;
  }
}

void ComputeColdsprayEnergy::compute_vector()
{
  invoked_vector = update->ntimestep;
  double **state = fixint->state;
  double **v = atom->v;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  double loc[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    loc[0] += 0.5 * rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    for (int k = 0; k < 8; k++) loc[1 + k] += state[i][COLS[k]];
    loc[9] += state[i][ST_SE] - state[i][ST_SEREC];
    loc[10] += state[i][ST_BE];
    loc[11] += state[i][ST_BD];
  }
  double sum[12];
  MPI_Allreduce(loc, sum, 12, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < 9; k++) vector[k] = sum[k];
  vector[10] = sum[9];
  vector[11] = sum[10];
  vector[12] = sum[11];
  vector[9] = 0.0;
  for (int k = 0; k < 8; k++) vector[9] += vector[k];
  vector[9] += vector[10] + vector[11] + vector[12] - vector[8];
}

double ComputeColdsprayEnergy::memory_usage()
{
  return (double) NCOL * nmax * sizeof(double);
}
