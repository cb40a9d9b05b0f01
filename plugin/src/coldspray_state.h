// SPDX-License-Identifier: GPL-2.0-or-later
// Column layout of the per-particle state that fix coldspray/integrate owns and migrates with
// the atoms. Shared by the pair styles, the boundary fix and the energy compute.
#ifndef COLDSPRAY_STATE_H
#define COLDSPRAY_STATE_H

namespace coldspray {
enum StateColumn {
  S_XX = 0, S_YY, S_ZZ, S_XY, S_XZ, S_YZ,    // deviatoric Cauchy stress [Pa]
  ST_PRESS,      // pressure, compression positive [Pa]
  ST_EP,         // equivalent plastic strain
  ST_EPDOT,      // instantaneous equivalent plastic strain rate [1/s]
  ST_DAMAGE,     // Johnson-Cook damage D in [0,1]
  ST_HEAT,       // heat from plastic work (Taylor-Quinney), and viscosity if `vischeat yes` [J]
  ST_SE,         // integrated elastic stress work, deviatoric + volumetric (all of the EOS) [J]
  ST_PD,         // ALLPD: plastic dissipation [J]
  ST_VD,         // ALLVD: artificial-viscosity dissipation [J]
  ST_AE,         // ALLAE: hourglass (artificial) energy [J]
  ST_FD,         // ALLFD: frictional dissipation [J]
  ST_DMD,        // ALLDMD: energy released by damage [J]
  ST_CE,         // ALLCE: elastic contact energy, current value [J]
  ST_WK,         // ALLWK: work done on the particle by a held boundary [J]
  ST_TEMP,       // temperature [K]
  ST_JAC,        // J = V/V0 with respect to the initial configuration
  ST_NPART,      // number of body partners in the reference configuration
  ST_SEREC,      // ALLSE: recoverable elastic energy of the current stress, V (s:s/4G + p^2/2K) [J]
  ST_QV,         // volumetric artificial viscous pressure q of the last step, compression positive [Pa]
  ST_EPCUT,      // plastic strain gathered below the triaxiality cut-off (JC damage not grown there)
  ST_DCUT,       // JC damage the cut-off withheld: sum of dep / ep_f over those increments
  // ---- exact work booking of the velocity-dependent pair and boundary forces (fix coldspray/integrate) ----
  ST_PEND0,      // per channel (CH_*): the work of the last force still due in the next initial half kick,
                 // as (power at the synchronous velocity v(n+1) [W], F.a [W/s]); 2 * NCHAN columns
  // ---- interface bonding (pair coldspray/contact, bond_* keywords) ----
  ST_BE = ST_PEND0 + 8,    // ALLBE: recoverable elastic energy of the particle's cohesive bonds, current value [J]
  ST_BD,         // ALLBD: fracture work dissipated by the particle's bonds, accumulated [J]
  ST_NCONT,      // contact pairs this step: other-body partners in overlap or bonded
  ST_NBOND,      // bond slots in use (intact bonds, possibly damaged)
  ST_BOND0,      // first of NBOND_SLOTS slots of BOND_FIELDS values: partner tag, r_b, largest opening;
                 // these columns exist only in a run where some type pair bonds (below)
};
// The state has NSTATE_BASE columns, or NSTATE_BONDED with the bond slots: fix coldspray/integrate
// adds the slots at init when pair coldspray/contact bonds some type pair (or a restart file holds
// them), so a run without bonding does not carry 36 empty columns a row.
constexpr int NSTATE_BASE = ST_BOND0;
constexpr int BOND_FIELDS = 3;    // per slot: partner tag, pair distance at bonding r_b [m], largest opening [m]
constexpr int NBOND_SLOTS = 12;   // bonds per particle
constexpr int NSTATE_BONDED = ST_BOND0 + BOND_FIELDS * NBOND_SLOTS;
// Work channels of the velocity-dependent forces whose work fix coldspray/integrate books exactly
// (docs/numerics.md, "Energy balance and the time step"): hourglass (ALLAE), pairwise viscosity
// (ALLVD), friction (ALLFD), absorbing layer (ALLWK). Per channel the force styles add, per local
// particle, the channel's force on it (3) and its share of the pair power at the force-time
// velocity (1) into fix coldspray/integrate's `chan` array.
enum WorkChannel { CH_AE = 0, CH_VD, CH_FD, CH_WK, NCHAN };
constexpr int CHAN_STRIDE = 4;    // fx fy fz power
static_assert(ST_BE == ST_PEND0 + 2 * NCHAN, "pending-work columns");
}    // namespace coldspray

#endif
