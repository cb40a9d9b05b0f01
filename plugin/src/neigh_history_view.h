// SPDX-License-Identifier: GPL-2.0-or-later
// The head of LAMMPS' fix NEIGH_HISTORY (per-pair contact history, kept per neighbour entry and
// carried through neighbour-list rebuilds, atom migration and restart files), whose header the
// lammps wheel does not ship. Only its leading data members are named here, in the order and with
// the types of the pinned lammps==2025.7.22.4.0; pair coldspray/contact checks this layout against
// the values the fix's constructor sets before it uses the fix (a wheel with another layout is
// refused with a message, not read).
#ifndef COLDSPRAY_NEIGH_HISTORY_VIEW_H
#define COLDSPRAY_NEIGH_HISTORY_VIEW_H

#include "fix.h"

namespace LAMMPS_NS {

class NeighHistoryView : public Fix {
 public:
  int nlocal_neigh, nall_neigh, use_bit_flag;
  int **firstflag;        // per owned atom: a flag per neighbour entry (1: the entry has history)
  double **firstvalue;    // per owned atom: the history values of each neighbour entry (dnum each)
  class Pair *pair;       // the pair style whose neighbour list the history follows
  int newton_pair, dnum, dnumbytes;
};

}    // namespace LAMMPS_NS

#endif
