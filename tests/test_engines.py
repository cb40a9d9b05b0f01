# SPDX-License-Identifier: GPL-2.0-or-later
"""The engine modules (workflow/engines/): each deck's thermo columns pair with its values, the
interface columns are the ones the store has units for, a bare log is attributed to the engine
that wrote it, and the stock engine refuses every coldspray-only option by its field."""
import re

import pytest

from coldspray import lammps_inputs
from coldspray.workflow.config import load_study, parse_study
from coldspray.workflow.deck import build_deck
from coldspray.workflow.engines import ENGINE_NAMES, engine_of_table, get_engine
from coldspray.workflow.engines.coldspray import INTERFACE_QUANTITIES
from coldspray.workflow.errors import StudyError
from coldspray.workflow.thermo import BOND_UNITS, INTERFACE_UNITS

SHIPPED = sorted(lammps_inputs.studies())


def _thermo(deck_text: str):
    """(names from thermo_modify colname, values of thermo_style custom) of a rendered deck."""
    style = re.search(r"^thermo_style\s+custom (.*)$", deck_text, re.M).group(1).split()
    modify = re.search(r"^thermo_modify .*$", deck_text, re.M).group(0)
    names = dict((int(i), n) for i, n in re.findall(r"colname (\d+) (\S+)", modify))
    return names, style


# every shipped study, and with [bonding] enabled those whose engine has bonding
CASES = [(n, False) for n in SHIPPED] + [
    (n, True) for n in SHIPPED if get_engine(load_study(lammps_inputs.studies()[n]).engine).has_bonding]


@pytest.mark.parametrize("name,bonding", CASES)
def test_every_thermo_value_has_its_column(name, bonding):
    study = load_study(lammps_inputs.studies()[name])
    if bonding and not study.bonding.enabled:
        study = parse_study(study.text + "\n[bonding]\nenabled = true\nstrength = 3e8\n", source=name)
    deck = build_deck(study, 700.0)
    names, values = _thermo(deck.render())
    columns = deck.thermo_columns()
    assert len(values) == len(columns) == len(names) + 1  # column 1 keeps LAMMPS' name Step
    assert [names[i] for i in range(2, len(values) + 1)] == columns[1:]
    assert len(set(columns)) == len(columns)
    # each energy channel reads its own group's variable or compute
    for col, val in zip(columns, values):
        head, _, group = col.partition("_")
        if head.startswith("ALL") or head in ("ETOTAL", "TMAX"):
            assert val.endswith(f"_{group}") or val == "v_ce_total", (col, val)


def test_interface_columns_are_those_the_store_has_units_for():
    assert INTERFACE_QUANTITIES == tuple(INTERFACE_UNITS) + tuple(BOND_UNITS)


@pytest.mark.parametrize("engine", ENGINE_NAMES)
def test_a_bare_log_is_attributed_to_the_engine_that_wrote_it(engine):
    study = load_study(lammps_inputs.studies()["seed-2d" if engine == "coldspray" else "seed-2d-stock"])
    assert study.engine == engine
    table = {c: [0.0] for c in build_deck(study, 500.0).thermo_columns()}
    assert engine_of_table(table) == engine


STOCK = lammps_inputs.studies()["seed-2d-stock"].read_text()


@pytest.mark.parametrize("extra,field", [
    ("[contact]\nfriction = 0.2\n", "contact.friction"),
    ("[bonding]\nenabled = true\n", "bonding.enabled"),
    ("[numerics]\ndamage_d3 = \"as-printed\"\n", "numerics.damage_d3"),
    ("[numerics]\ndamage_cutoff = -0.5\n", "numerics.damage_cutoff"),
    ("[numerics]\ndamage_scope = \"substrate\"\n", "numerics.damage_scope"),
    ("[numerics]\ndamage_width = 1e-6\n", "numerics.damage_width"),
])
def test_stock_refuses_coldspray_only_options_by_field(extra, field):
    text = STOCK.replace("friction = 0.0\n", "")
    table = extra.split("\n", 1)[0]
    if table in text:  # add the key to the study's own table
        text = text.replace(table + "\n", extra, 1)
    else:
        text += "\n" + extra
    with pytest.raises(StudyError, match=re.escape(field) + ": .*needs engine = 'coldspray'"):
        parse_study(text, source="stock")
    assert parse_study(text.replace('engine = "stock"', 'engine = "coldspray"'), source="cs")


def test_default_friction_differs_per_engine():
    text = STOCK.replace("friction = 0.0", "")
    assert parse_study(text).contact.friction == 0.0
    assert parse_study(text.replace('engine = "stock"', 'engine = "coldspray"')).contact.friction == 0.3


def test_unknown_engine_names_the_known_ones():
    with pytest.raises(KeyError, match="'abaqus'; known: stock, coldspray"):
        get_engine("abaqus")


def test_damage_scope_needs_damage_and_names_what_to_set():
    text = lammps_inputs.studies()["seed-2d"].read_text().replace(
        "[numerics]\n", '[numerics]\ndamage = false\ndamage_scope = "powder"\n', 1)
    with pytest.raises(StudyError, match=r"numerics\.damage_scope: 'powder' needs damage = true.*damage_scope = 'all'"):
        parse_study(text, source="s.toml")
    ok = parse_study(text.replace("damage = false\n", ""), source="s.toml")
    assert ok.numerics.damage_scope == "powder"
    # the default, "all", keeps the digest of the folders made before the key existed
    plain = parse_study(lammps_inputs.studies()["seed-2d"].read_text(), source="p.toml")
    assert "damage_scope" not in plain.setup()["numerics"]


def test_nonlocal_damage_needs_damage_and_keeps_old_digests():
    text = lammps_inputs.studies()["seed-2d"].read_text().replace(
        "[numerics]\n", "[numerics]\ndamage = false\ndamage_width = 1e-6\n", 1)
    with pytest.raises(StudyError, match=r"numerics\.damage_width: 1e-06 m needs damage = true"):
        parse_study(text, source="s.toml")
    plain = parse_study(lammps_inputs.studies()["seed-2d"].read_text(), source="p.toml")
    assert "damage_width" not in plain.setup()["numerics"]  # 0 (local): the digest of before
