# SPDX-License-Identifier: GPL-2.0-or-later
"""summary.json from `coldspray analyse DIR` on a real small run: keys, units, and values
checked against study.h5 (read through the store, recomputed here by hand)."""
import json
import math

import numpy as np
import pytest

from coldspray.cli import main
from coldspray.workflow.store import Store

pytestmark = pytest.mark.lammps

CASE_KEYS = {"velocity", "status", "cause", "end_time", "wall_time", "E0", "energy", "channel_sum", "ETOTAL",
             "ALLIE", "recovery", "ALLVD_over_E0", "ALLAE_over_E0", "ALLAE_over_ALLIE", "numerical_share",
             "numerical_share_failed", "ALLSE_share", "energy_balance_error", "crater_depth", "particles",
             "substrate_failed", "erosion", "damage_cutoff", "engine_build"}
PARTICLE_KEYS = {"label", "outcome", "restitution", "final_velocity", "impact_speed", "crater_depth",
                 "flattening", "peak_temperature", "peak_plastic_strain", "attached_restitution",
                 "attached_velocity", "attached_fraction"}


def _strict(text):
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def summary(sweep_run):
    study, out, cases = sweep_run
    assert main(["analyse", str(out)]) == 0
    return out, _strict((out / "summary.json").read_text())


def test_summary_keys_and_units(summary):
    out, s = summary
    assert s["schema_version"] == 1 and s["study"] == "elastic-2d" and s["dimension"] == 2
    assert s["energy_unit"] == "J/m" and s["units"]["energy"] == "J/m"
    assert s["units"]["velocity"] == "m/s" and s["units"]["crater_depth"] == "m"
    assert s["units"]["peak_temperature"] == "K" and s["units"]["recovery_window"] == "s"
    assert s["recovery_window"] == pytest.approx(10e-9)
    assert set(s["window"]) >= {"lower", "upper", "open_low", "open_high", "flat"}
    assert [c["velocity"] for c in s["cases"]] == [20.0, 50.0, 80.0]
    for c in s["cases"]:
        assert set(c) == CASE_KEYS and c["status"] == "ok"
        assert c["engine_build"] is None  # the stock engine loads no plugin
        assert c["numerical_share_failed"] is None  # nor books the parts in failed material
        assert set(c["recovery"]) == set(c["energy"]) and "total" in c["recovery"]
        for st in c["recovery"].values():
            assert {"end", "mean", "min", "max"} <= set(st)
        assert c["particles"] and all(set(p) == PARTICLE_KEYS for p in c["particles"])
    # every key that carries a number has its unit in the map
    numeric = {k for c in s["cases"] for k, v in c.items() if isinstance(v, (int, float))} - {"velocity"}
    erosion = {k for c in s["cases"] for k, v in c["erosion"].items() if isinstance(v, (int, float))
               and not isinstance(v, bool)}
    erosion |= {k for c in s["cases"] for p in c["erosion"]["particles"].values() for k, v in p.items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)}
    assert numeric | erosion <= set(s["units"])
    assert s["erosion_velocity"] == {"Ti-elastic": {"Ti-elastic": None}}  # elastic: nothing fails by 80 m/s


def test_summary_values_match_the_store(summary):
    out, s = summary
    store = Store(out / "study.h5")
    for entry in s["cases"]:
        c = store.read_case(entry["velocity"])
        e = c.energy["total"]
        for g, chans in c.energy.items():  # every channel of every group, at the end time
            assert set(entry["energy"][g]) == set(chans)
            for ch, arr in chans.items():
                assert entry["energy"][g][ch] == pytest.approx(float(arr[-1]), rel=1e-12, abs=1e-300)
        bond = e["ALLPD"] + e["ALLFD"]
        r = np.where(bond > 0, e["ALLSE"] / np.where(bond > 0, bond, 1), np.nan)
        late = (c.time >= c.time[-1] - 10e-9) & np.isfinite(r)
        rec = entry["recovery"]["total"]
        assert rec["end"] == pytest.approx(r[-1], rel=1e-12)
        assert rec["min"] == pytest.approx(np.min(r[late])) and rec["max"] == pytest.approx(np.max(r[late]))
        tl, rl = c.time[late], r[late]
        assert rec["mean"] == pytest.approx(np.sum(0.5 * (rl[1:] + rl[:-1]) * np.diff(tl)) / (tl[-1] - tl[0]),
                                            rel=1e-9)
        assert rec["min"] <= rec["mean"] <= rec["max"]
        e0 = float(e["ALLKE"][0])
        assert entry["E0"] == pytest.approx(e0)
        assert entry["ALLVD_over_E0"] == pytest.approx(float(e["ALLVD"][-1]) / e0)
        allie = sum(float(e[k][-1]) for k in ("ALLSE", "ALLPD", "ALLVD", "ALLAE", "ALLDMD", "ALLTW") if k in e)
        assert entry["ALLIE"] == pytest.approx(allie)
        ae = float(e["ALLAE"][-1]) if "ALLAE" in e else 0.0
        assert entry["ALLAE_over_ALLIE"] == pytest.approx(ae / allie)
        assert entry["energy_balance_error"] == pytest.approx(float(np.max(np.abs(e["ETOTAL"] - e["ETOTAL"][0]))
                                                                    / abs(e["ETOTAL"][0])))
        assert entry["channel_sum"] == pytest.approx(entry["ETOTAL"], rel=1e-9)  # nothing left out
        labels = sorted(c.velocity_of)
        assert [p["label"] for p in entry["particles"]] == labels
        for p in entry["particles"]:
            v = c.velocity_of[p["label"]][:, -1]
            assert p["restitution"] == pytest.approx(-v[-1] / v[0])
            assert 0.5 < p["attached_fraction"] <= 1.0
            if p["attached_fraction"] == 1.0:  # the whole particle: its mean velocity is the centre of mass's
                assert p["attached_restitution"] == pytest.approx(p["restitution"], rel=1e-6, abs=1e-9)
            assert p["outcome"] in ("rebounded", "approaching", "stuck")
            assert p["peak_temperature"] is None  # the stock engine has no temperature: null, not NaN
            assert p["crater_depth"] >= 0.0 and p["flattening"] > 0.0 and math.isfinite(p["peak_plastic_strain"])


def test_summary_window_matches_the_api(summary):
    import coldspray
    out, s = summary
    w = coldspray.open_results(out).window()  # the API's window uses the mean R too
    assert s["window"]["statistic"] == "mean"
    for k in ("lower", "upper"):
        assert s["window"][k] == pytest.approx(getattr(w, k))
    for k in ("open_low", "open_high", "flat"):
        assert s["window"][k] == getattr(w, k)
