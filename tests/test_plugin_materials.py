# SPDX-License-Identifier: GPL-2.0-or-later
"""Material laws of the coldspray plugin, checked outside LAMMPS through the ctypes shim
(plugin/src/material_shim.cpp -> material_models.h) against the closed-form equations."""
import ctypes
import math
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support  # noqa: E402

pytestmark = pytest.mark.plugin

# Ti6Al4V, paper Table 1 (Al+Ti on Ti6Al4V, Abaqus/Explicit): rho0 4.5 g/cm3, c0 5130 m/s,
# s 1.028, Gamma0 1.23; JC A 862 MPa, B 331 MPa, n 0.34, C 0.014, m 0.8, Tmelt 1878 K,
# Ttrans 298 K; failure d1..d5 = -0.09 0.25 -0.5 0.014 3.87.
RHO0, C0, S, G0 = 4500.0, 5130.0, 1.028, 1.23
JC = dict(A=862e6, B=331e6, n=0.34, C=0.014, epdot0=1.0, m=0.8, Ttrans=298.0, Tmelt=1878.0)
DMG = (-0.09, 0.25, -0.5, 0.014, 3.87)


@pytest.fixture(scope="module")
def lib():
    try:
        return testing_support.material_shim()
    except Exception as exc:  # pragma: no cover - only when no compiler/cmake
        pytest.skip(f"plugin could not be built: {exc}")


def eos_formula(eta, Em):
    return RHO0 * C0**2 * eta / (1 - S * eta) ** 2 * (1 - G0 * eta / 2) + G0 * RHO0 * Em


def jc_formula(ep, epdot, T, p=JC):
    Ts = min(1.0, max(0.0, (T - p["Ttrans"]) / (p["Tmelt"] - p["Ttrans"])))
    rate = 1 + p["C"] * math.log(max(epdot / p["epdot0"], 1.0))
    return (p["A"] + p["B"] * ep ** p["n"]) * rate * (1 - Ts ** p["m"])


def epf_formula(triax, rr, Ts):
    d1, d2, d3, d4, d5 = DMG
    return (d1 + d2 * math.exp(d3 * triax)) * (1 + d4 * math.log(max(rr, 1.0))) * (1 + d5 * Ts)


@pytest.mark.parametrize("eta", [-0.2, -0.05, -1e-4, 1e-4, 0.05, 0.2, 0.4])
@pytest.mark.parametrize("Em", [0.0, 2.5e5])
def test_eos_matches_formula_both_signs(lib, eta, Em):
    p = lib.cs_eos_pressure(RHO0, C0, S, G0, eta, Em)
    ref = eos_formula(eta, Em)
    assert abs(p - ref) <= 1e-9 * abs(ref)
    if Em == 0.0:
        assert (p > 0) == (eta > 0)  # compression gives positive pressure


def test_eos_energy_term_is_a_pressure(lib):
    # particles at rest (eta = 0) with internal energy must be compressed, not in tension
    assert lib.cs_eos_pressure(RHO0, C0, S, G0, 0.0, 1.0e5) == pytest.approx(G0 * RHO0 * 1.0e5, rel=1e-12)


@pytest.mark.parametrize("ep", [0.0, 0.01, 0.3, 1.0, 2.5])
@pytest.mark.parametrize("epdot", [0.1, 1.0, 1e3, 1e7])
@pytest.mark.parametrize("T", [200.0, 298.0, 600.0, 1200.0, 1878.0, 2000.0])
def test_jc_flow_stress(lib, ep, epdot, T):
    got = lib.cs_jc_flow_stress(*JC.values(), ep, epdot, T)
    ref = jc_formula(ep, epdot, T)
    assert got == pytest.approx(ref, rel=1e-12, abs=1e-6)


def test_jc_thermal_softening_is_on(lib):
    cold = lib.cs_jc_flow_stress(*JC.values(), 0.2, 1e5, 298.0)
    hot = lib.cs_jc_flow_stress(*JC.values(), 0.2, 1e5, 1000.0)
    Ts = (1000.0 - 298.0) / (1878.0 - 298.0)
    assert hot / cold == pytest.approx(1 - Ts**0.8, rel=1e-12)


@pytest.mark.parametrize("triax", [-1.0, -1 / 3, 0.0, 1 / 3, 2 / 3])
@pytest.mark.parametrize("rr", [0.5, 1.0, 1e4])
@pytest.mark.parametrize("Ts", [0.0, 0.3, 1.0])
def test_jc_failure_strain_eq3(lib, triax, rr, Ts):
    got = lib.cs_jc_failure_strain(*DMG, triax, rr, Ts)
    ref = max(epf_formula(triax, rr, Ts), 1e-6)
    assert got == pytest.approx(ref, rel=1e-12)


def test_library_ti_fails_at_small_strains_away_from_compression(lib):
    """Why Ti never bonds (docs/validation.md, "Ti on Ti"): the library's Ti, through the engine's
    law at 1e8 1/s and 298 K, fails at a plastic strain of 0.18 at triaxiality +1/3, 0.23 at 0,
    and at once above ln(3)/0.48 = 2.29, where d1 + d2 exp(d3 eta) turns negative; far below
    the bonding threshold 1.32 calibrated on Cu/Cu."""
    from coldspray.workflow.materials import load_library
    ti = load_library()["Ti"]
    d = (ti.jc_d1, ti.jc_d2, ti.jc_d3, ti.jc_d4, ti.jc_d5)
    rr = 1e8 / ti.jc_epdot0
    # by hand from seed Table 1 (-0.09, 0.27, printed +0.48 in JC85's sign, 0.014, 3.87):
    # (-0.09 + 0.27 e^-0.16) (1 + 0.014 ln 1e8) = 0.1762; -0.09 + 0.27 = 0.18 -> 0.2264
    assert lib.cs_jc_failure_strain(*d, 1 / 3, rr, 0.0) == pytest.approx(0.1762, abs=2e-4)
    assert lib.cs_jc_failure_strain(*d, 0.0, rr, 0.0) == pytest.approx(0.2264, abs=2e-4)
    eta0 = math.log(3.0) / 0.48
    assert lib.cs_jc_failure_strain(*d, eta0 - 0.01, rr, 0.0) > 1e-4
    assert lib.cs_jc_failure_strain(*d, eta0 + 0.01, rr, 0.0) == pytest.approx(1e-6)


@pytest.mark.parametrize("T", [298.0, 900.0])
def test_return_map_uses_instantaneous_rate(lib, T):
    G, ep, dt = 44e9, 0.1, 1e-9
    q_trial = 2.0e9
    dep = lib.cs_jc_return_map(*JC.values(), q_trial, G, ep, dt, T)
    assert dep > 0
    # consistency: q_trial - 3 G dep == sigma_y(ep + dep, dep/dt, T)
    assert q_trial - 3 * G * dep == pytest.approx(jc_formula(ep + dep, dep / dt, T), rel=1e-9)


@pytest.mark.parametrize("over", [1.02, 2.0])    # dep below / above 1e-2 ep (series / power law)
@pytest.mark.parametrize("T", [298.0, 900.0])
def test_return_map_solves_to_round_off(lib, over, T):
    # the return map takes (ep + dep)^n from a binomial series when dep <= 1e-2 ep: the yield
    # condition must still hold to round-off, as with the power law
    G, ep, dt = 44e9, 0.2, 1e-9
    q_trial = over * jc_formula(ep, 0.0, T)
    dep = lib.cs_jc_return_map(*JC.values(), q_trial, G, ep, dt, T)
    assert (dep <= 1e-2 * ep) == (over < 1.5)
    assert q_trial - 3 * G * dep == pytest.approx(jc_formula(ep + dep, dep / dt, T), rel=1e-13)


def test_return_map_elastic_below_yield(lib):
    assert lib.cs_jc_return_map(*JC.values(), 0.5e9, 44e9, 0.0, 1e-9, 298.0) == 0.0


@pytest.mark.parametrize("triax", [-2.0, -0.34, -1 / 3 + 1e-9, 0.0, 0.5])
def test_damage_increment_with_triaxiality_cutoff(lib, triax):
    f = lib.cs_jc_damage_increment
    f.restype = ctypes.c_double
    f.argtypes = [ctypes.c_double] * 9
    dep = 1e-3
    got = f(*DMG, dep, triax, 10.0, 0.2)
    ref = 0.0 if triax < -1 / 3 else dep / max(epf_formula(triax, 10.0, 0.2), 1e-6)
    assert got == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("cut, triax", [(-1.0, -0.9), (-1.0, -1.1), (-1e3, -50.0), (0.0, -0.1)])
def test_damage_cutoff_is_a_parameter(lib, cut, triax):
    """numerics.damage_cutoff reaches the damage law: no growth below it, JC85 above it."""
    f = lib.cs_jc_damage_increment_cut
    f.restype = ctypes.c_double
    f.argtypes = [ctypes.c_double] * 10
    dep = 1e-3
    got = f(*DMG, cut, dep, triax, 10.0, 0.2)
    ref = 0.0 if triax < cut else dep / max(epf_formula(triax, 10.0, 0.2), 1e-6)
    assert got == pytest.approx(ref, rel=1e-12)
