"""The results reader refuses every corrupt or incomplete file with one clear message."""
from __future__ import annotations

import pytest

from pa10_fidelity import FidelityError, ResultsFileError, parse_results, read_results

pytestmark = pytest.mark.parallel

HEADER = "controller,platform,arm,joint,wmise,wmcnr"

RUN = "".join(f"PD,zero,sine,{j},1.0e-5,1.0e-2\n" for j in ("S1", "S2", "E1", "E2", "W1", "W2"))


def test_reads_a_campaign_table(tmp_path):
    (tmp_path / "results.csv").write_text(HEADER + "\n" + RUN)
    results = read_results(tmp_path)  # the campaign's directory is accepted
    assert len(results) == 6 and results.runs == (("PD", "zero", "sine"),)
    assert results.get("PD", "zero", "sine", "S2").wmise == 1.0e-5
    assert results.get("PD", "zero", "sine", "S2").line == 3


def test_thesis_spelling_is_canonicalised():
    results = parse_results(HEADER + "\n" + RUN.replace("PD,", "Wen-Bayard,"))
    assert results.runs == (("W-B_FULL", "zero", "sine"),)


def test_byte_order_mark_and_crlf():
    results = parse_results("\ufeff" + (HEADER + "\n" + RUN).replace("\n", "\r\n"))
    assert len(results) == 6


def test_wmcnr_column_optional():
    text = "controller,platform,arm,joint,wmise\n" + "".join(
        f"PD,zero,sine,{j},1.0e-5\n" for j in ("S1", "S2", "E1", "E2", "W1", "W2"))
    assert parse_results(text).get("PD", "zero", "sine", "S1").wmcnr is None


@pytest.mark.parametrize(("text", "message"), [
    ("", "empty file"),
    ("   \n", "empty file"),
    (HEADER + "\n", "header only, no rows"),
    ("a,b,c\n1,2,3\n", "lacks controller, platform, arm, joint, wmise"),
    (HEADER + "\n" + RUN + "PD,zero,ssine,S1,1.0e-5\n", "line 8: 5 cells, expected 6 (truncated or corrupt row)"),
    (HEADER + "\n" + RUN.replace("PD,zero,sine,E1", "PDX,zero,sine,E1"), "line 4: unknown controller 'PDX'; valid: PD, PID"),
    (HEADER + "\n" + RUN.replace(",W2,", ",W3,"), "line 7: unknown joint 'W3'; valid: S1, S2"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5", "E1,nan"), "line 4: wmise is nan (must be finite)"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5", "E1,inf"), "wmise is inf (must be finite)"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5", "E1,0"), "wmise is 0 (must be > 0"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5", "E1,-1e-5"), "wmise is -1e-05 (must be > 0"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5", "E1,abc"), "wmise 'abc' is not a number"),
    (HEADER + "\n" + RUN.replace("E1,1.0e-5,1.0e-2", "E1,1.0e-5,-inf"), "wmcnr is -inf (must be finite)"),
    (HEADER + "\n" + RUN + RUN.splitlines(keepends=True)[0], "line 8: PD/zero/sine/S1 already on line 2"),
    (HEADER + "\n" + RUN.replace("PD,zero,sine,W2,1.0e-5,1.0e-2\n", ""),
     "run PD/zero/sine is incomplete: no row for joint(s) W2"),
    (HEADER + "\n" + RUN.replace("PD,zero,sine,S1", ",zero,sine,S1"), "unknown controller ''"),
    (HEADER + "\n" + RUN.replace("PD,zero,sine,S1", "PD,,sine,S1"), "empty platform or arm"),
    ("\x00\x01binary", "binary data"),
])
def test_refusals(text, message):
    with pytest.raises(ResultsFileError) as info:
        parse_results(text, "r.csv")
    assert message in str(info.value)
    assert str(info.value).startswith("r.csv")
    assert "\n" not in str(info.value)
    assert isinstance(info.value, FidelityError) and isinstance(info.value, ValueError)


def test_unreadable_files(tmp_path):
    with pytest.raises(ResultsFileError, match="cannot read"):
        read_results(tmp_path / "absent.csv")
    (tmp_path / "latin.csv").write_bytes(b"controller\xff\n")
    with pytest.raises(ResultsFileError, match="not UTF-8"):
        read_results(tmp_path / "latin.csv")


def test_full_synthetic_table_parses(make_csv):
    results = parse_results(make_csv(lambda c: 1.5))
    assert len(results) == 3276 and len(results.runs) == 14 * 39
