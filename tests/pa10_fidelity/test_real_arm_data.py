"""The data file: counts, completeness, values, a dozen cells checked by hand against the seed text."""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

from pa10_fidelity import JOINTS, DataFileError, FidelityError, UnknownNameError, load_real_arm
from pa10_fidelity.real_arm import parse

pytestmark = pytest.mark.parallel

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "src/pa10_fidelity/tools/extract_thesis_tables.py"
SEED = Path("/work/shared/seed/000_b1742e4f3cd72957.txt")
DATA = ROOT / "src/pa10_fidelity/pa10_fidelity/data/real_arm.yaml"
CONTROLLERS_39 = 39


@pytest.fixture(scope="module")
def data():
    return load_real_arm()


def test_table_set_and_counts(data):
    numbers = data.table_numbers
    assert [n for n in numbers if n.startswith("E.")] == [f"E.{i}" for i in range(1, 15)]
    assert [n for n in numbers if n.startswith("7.")] == [f"7.{i}" for i in range(1, 13)]
    assert [n for n in numbers if n.startswith("5.")] == [f"5.{i}" for i in range(5, 11)]
    assert "8.2" in numbers
    e = data.appendix_e()
    assert len(e) == 14
    assert all(len(t.rows) == CONTROLLERS_39 and t.cell_count == 234 for t in e)
    assert sum(t.cell_count for t in e) == 3276
    assert len(list(data.cells())) == 3276
    assert all(len(t.rows) == 5 and t.cell_count == 30 for t in data.tables_of("torque_wmise"))
    counts = {n: data.table(n).cell_count for n in ("5.5", "5.6", "5.7", "5.8", "5.9", "5.10")}
    assert counts == {"5.5": 60, "5.6": 60, "5.7": 66, "5.8": 66, "5.9": 66, "5.10": 66}
    assert data.table("8.2").cell_count == 18


def test_every_cell_positive_finite_and_named(data):
    from cuesim_bridge import platform_trajectory_names
    from pa10_controllers import controller_names, trajectory_names

    for table in data.tables.values():
        assert table.rows, table.number
        for row, values in table.rows.items():
            assert len(values) == len(table.columns)
            assert all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in values), (table.number, row)
        if table.kind in ("angle_wmise", "wmcnr"):
            assert set(table.rows) <= set(controller_names()), table.number
        if table.platform is not None:
            assert table.platform in platform_trajectory_names()
        assert table.arm in trajectory_names()
    assert data.appendix_e_controllers[0] == "PD" and data.appendix_e_controllers[-1] == "PA10_vel"
    assert "grv_PD" not in data.appendix_e_controllers


def test_platforms_arms_and_split(data):
    e = {t.number: (t.platform, t.arm, t.split) for t in data.appendix_e()}
    platforms = ["zero", "sin_r2p0", "sin_r0p2", "sin_r1p2_pi2", "sin2_s20", "sin2_s20_2", "sea_all_2"]
    for i, platform in enumerate(platforms):
        split = "train" if i < 3 else "heldout"
        assert e[f"E.{2 * i + 1}"] == (platform, "sine", split)
        assert e[f"E.{2 * i + 2}"] == (platform, "ssine", split)
    seven = {t.number: (t.platform, t.arm) for t in data.tables_of("torque_wmise")}
    assert seven["7.1"] == ("sin_r2p0", "sine") and seven["7.4"] == ("sin_r0p2", "ssine")
    assert seven["7.5"] == ("sin_r2p2", "sine") and seven["7.8"] == ("sin_r1p2_pi2", "ssine")
    assert seven["7.9"] == ("sin2_s20", "sine") and seven["7.12"] == ("sin2_s20_2", "ssine")
    assert [t.number for t in data.tables_of("torque_wmise", "train")] == ["7.1", "7.2", "7.3", "7.4"]
    assert data.train_platforms == ("zero", "sin_r2p0", "sin_r0p2")


# Read off the seed text by hand (line numbers of /work/shared/seed/000_b1742e4f3cd72957.txt)
SPOT_CHECKS = [
    ("E.1", "PD", "S2", 2.76e-4),               # line 4333
    ("E.1", "PA10_vel", "S1", 1.12e-2),         # line 4370
    ("E.2", "PD", "S2", 1.57e-4),               # line 4376
    ("E.2", "W-B_noCC_adap", "S1", 9.28e-7),    # line 4404
    ("E.3", "slid", "E1", 4.61e-4),             # line 4463
    ("E.14", "S-L_noCC_adap", "W2", 7.16e-7),   # line 4928
    ("E.14", "PA10_vel", "S1", 1.13e-2),        # line 4929
    ("E.14", "grv_frc_sat_sl_s_rp", "W2", 1.05e-6),
    ("E.13", "PA10_vel", "W1", 2.02e-4),
    ("7.1", "no platform", "S1", 0.12358),
    ("7.6", "no mPF", "S2", 0.00565),
    ("7.8", "no platform", "E1", 0.35562),
    ("7.12", "full model", "S1", 0.02279),      # the '<b>S</b> 1' header
    ("5.5", "PD", "W2", 5.54e-9),               # asinestep WMISE
    ("5.8", "Slotine-Li", "E2", 10.060),        # ssine WMCNR, thesis spelling
    ("5.9", "PA10 velocity", "W1", 8.39e-5),    # sine WMISE
    ("5.10", "lin_FULL", "E2", 6.68e-3),        # sine WMCNR
]


@pytest.mark.parametrize(("table", "row", "joint", "value"), SPOT_CHECKS)
def test_spot_checks_against_the_text(data, table, row, joint, value):
    assert data.value(table, row, joint) == value


def test_chapter_5_assigned_by_content(data):
    kinds = {n: (data.table(n).kind, data.table(n).arm) for n in ("5.5", "5.6", "5.7", "5.8", "5.9", "5.10")}
    assert kinds == {"5.5": ("angle_wmise", "asinestep"), "5.6": ("wmcnr", "asinestep"),
                     "5.7": ("angle_wmise", "ssine"), "5.8": ("wmcnr", "ssine"),
                     "5.9": ("angle_wmise", "sine"), "5.10": ("wmcnr", "sine")}
    assert all(data.table(n).assigned_by for n in kinds)
    assert "PA10_vel" not in data.table("5.5").rows
    assert data.table("5.9").label("W-B_FULL") == "Wen-Bayard"


def test_table_8_2(data):
    t = data.table("8.2")
    assert t.columns == ("max_abs_qd_radps", "rated_radps", "percent_of_rated")
    assert t.value("S1", "max_abs_qd_radps") == 1.257 and t.value("E1", "max_abs_qd_radps") == 1.010
    assert t.value("E1", "percent_of_rated") == 55.0


def test_header_and_errata(data):
    text = DATA.read_text()
    assert text.startswith("# GENERATED by src/pa10_fidelity/tools/extract_thesis_tables.py")
    assert "sha256" in text.splitlines()[2]
    ids = {e.id for e in data.errata}
    assert {"captions-follow-tables", "appendix-f-repeats-e", "sin_r1p2pi2", "chapter-5-by-content",
            "table-8.2-e1"} <= ids
    assert data.source["sha256"] and data.source["file"] == SEED.name


def test_lookups_and_unknown_names(data):
    assert data.table("Table E.1") is data.table("e.1") is data.table("E.1")
    assert data.appendix_e_table("sin_r0p2", "ssine").number == "E.6"
    assert data.table("E.5").value("Wen-Bayard", "S1") == data.table("E.5").value("W-B_FULL", "S1")
    with pytest.raises(UnknownNameError, match=r"unknown table 'E\.15'; valid: E\.1, E\.2"):
        data.table("E.15")
    with pytest.raises(UnknownNameError, match="valid: PD, sat_sl"):
        data.value("E.1", "nope", "S1")
    with pytest.raises(UnknownNameError, match="valid: S1, S2, E1, E2, W1, W2"):
        data.value("E.1", "PD", "W3")
    with pytest.raises(UnknownNameError, match="valid: zero, sin_r2p0"):
        data.appendix_e_table("sin_r2p2", "sine")
    with pytest.raises(UnknownNameError, match="valid: sine, ssine"):
        data.appendix_e_table("zero", "dstep")
    with pytest.raises(UnknownNameError, match="valid: train, heldout"):
        data.tables_of("angle_wmise", "test")
    assert issubclass(UnknownNameError, FidelityError) and issubclass(FidelityError, ValueError)


def test_frozen(data):
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        data.table("E.1").number = "E.2"  # type: ignore[misc]
    with pytest.raises(TypeError):
        data.table("E.1").rows["PD"] = (1.0,) * 6  # type: ignore[index]
    assert JOINTS == data.table("E.1").columns


def test_bad_data_file_refused():
    with pytest.raises(DataFileError, match="not a pa10_fidelity.real_arm/1 file"):
        parse("format: other\n")
    with pytest.raises(DataFileError, match="bad layout"):
        parse("format: pa10_fidelity.real_arm/1\ntables: {}\n")


@pytest.mark.skipif(not SEED.exists(), reason="the thesis text is not on this machine")
def test_parser_reproduces_the_data_file():
    spec = importlib.util.spec_from_file_location("extract_thesis_tables", TOOL)
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = tool  # dataclasses look their module up
    try:
        spec.loader.exec_module(tool)
    finally:
        del sys.modules[spec.name]
    _, text = tool.build(SEED)
    assert text == DATA.read_text(), "the data file is stale: re-run tools/extract_thesis_tables.py"
    assert tool.main([str(SEED), "--out", str(DATA), "--check"]) == 0
    counts = tool.validate(tool.build(SEED)[0])
    assert counts["E.1"] == 234 and counts["7.12"] == 30 and counts["5.5"] == 60 and counts["8.2"] == 18
