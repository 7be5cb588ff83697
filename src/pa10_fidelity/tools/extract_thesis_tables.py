#!/usr/bin/env python3
"""Parse the real arm's measurements out of the thesis text ONCE into pa10_fidelity/data/real_arm.yaml.

    .venv/bin/python src/pa10_fidelity/tools/extract_thesis_tables.py [SEED.txt] [--out FILE] [--check]

Reads the extracted text of Wronka (2010) (default /work/shared/seed/000_b1742e4f3cd72957.txt) and
writes every number of

- Appendix E (angle WMISE of the real arm, Tables E.1-E.14: 39 controllers x 6 joints each),
- Tables 7.1-7.12 (torque WMISE between the real arm's filtered PID torques and 5 model variants),
- Tables 5.5-5.10 (chapter 5, fixed base: angle WMISE and WMCNR on asinestep, ssine, sine),
- Table 8.2 (peak |q_d-dot| of the sine reference, rated velocities, % of rated),

each with its table number, platform motion and arm trajectory under the project's names
(cuesim_bridge.platform_trajectory_names(), pa10_controllers.trajectory_names()) and controllers under
pa10_controllers.canonical_name. Every cell is the float of the digits the thesis prints. `--check` parses and
compares with the existing data file without writing (exit 1 when they differ).

How the text is laid out (verified here, not assumed): every table is a block of tab-separated lines
that starts with a header row (`controller<TAB>S1...` or `model \\ joint<TAB>S1...`) and its caption
is the first `Table X.Y:` line AFTER the block. Appendix E proves the order: its first block follows
the appendix's introduction directly and its last caption (E.14) is followed by the Appendix F heading.
"""
from __future__ import annotations

import argparse
import hashlib
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

DEFAULT_SEED = Path("/work/shared/seed/000_b1742e4f3cd72957.txt")
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "pa10_fidelity" / "data" / "real_arm.yaml"
JOINTS = ("S1", "S2", "E1", "E2", "W1", "W2")
FORMAT = "pa10_fidelity.real_arm/1"
TRAIN_PLATFORMS = ("zero", "sin_r2p0", "sin_r0p2")  # issue 12: E.1-E.6 and their Tables 7.x

# Table 7.x captions "PLAT: <words>" -> cuesim_bridge platform trajectory names (section 6.2, ch. 8)
PLATFORM_WORDS = {
    "roll sin": "sin_r2p0",
    "pitch sin": "sin_r0p2",
    "roll + pitch sin equal periods": "sin_r2p2",
    "roll + pitch sin different periods": "sin_r1p2_pi2",
    "sin sum (1)": "sin2_s20",
    "sin sum (2)": "sin2_s20_2",
}
# Appendix E captions spell the platform abbreviations of chapter 8, with one difference
CAPTION_PLATFORM_FIX = {"sin_r1p2pi2": "sin_r1p2_pi2"}
MODEL_VARIANTS = ("full model", "no mPF", "no mPV", "no mPV no mPF", "no platform")
NUMBER = re.compile(r"^[0-9]+\.[0-9]+(e[-+][0-9]+)?$")
CAPTION = re.compile(r"^Table ([0-9A-Z]+\.[0-9]+): (.*)$")


class ExtractError(RuntimeError):
    """The seed text does not have the layout this parser verified."""


@dataclass
class Block:
    header: list[str]
    rows: list[tuple[str, list[str]]]
    first_line: int  # 1-based line of the header
    caption_number: str
    caption: str
    caption_line: int


def _clean(cell: str) -> str:
    cell = re.sub(r"<[^>]+>", "", cell)  # Table 7.12's header: "<b>S</b> 1"
    return re.sub(r"\s+", "", cell) if re.fullmatch(r"\s*[SEW]\s*[0-9]\s*", cell) else cell.strip()


def read_blocks(lines: list[str]) -> list[Block]:
    """Every `controller` / `model \\ joint` table block with the caption that follows it."""
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        head = lines[i].split("\t")
        if head[0].strip() in ("controller", "model \\ joint") and len(head) == 7:
            header = [_clean(c) for c in head]
            if tuple(header[1:]) != JOINTS:
                raise ExtractError(f"line {i + 1}: header {header[1:]} is not {JOINTS}")
            start, rows = i, []
            i += 1
            while i < len(lines) and lines[i].strip():
                cells = lines[i].split("\t")
                if len(cells) != 7:
                    raise ExtractError(f"line {i + 1}: {len(cells)} cells, expected 7: {lines[i]!r}")
                label, values = cells[0].strip(), [c.strip() for c in cells[1:]]
                for v in values:
                    if not NUMBER.match(v):
                        raise ExtractError(f"line {i + 1}: {v!r} is not a number")
                rows.append((label, values))
                i += 1
            j = i
            while j < len(lines) and not CAPTION.match(lines[j].strip()):
                if lines[j].split("\t")[0].strip() in ("controller", "model \\ joint"):
                    raise ExtractError(f"line {start + 1}: table without a caption before line {j + 1}")
                j += 1
            if j == len(lines):
                raise ExtractError(f"line {start + 1}: no caption after the table")
            match = CAPTION.match(lines[j].strip())
            assert match is not None
            blocks.append(Block(header, rows, start + 1, match.group(1), match.group(2), j + 1))
        i += 1
    return blocks


def _canonical(label: str) -> str:
    from pa10_controllers import canonical_name

    return str(canonical_name(label))


def _platform_names() -> tuple[str, ...]:
    from cuesim_bridge import platform_trajectory_names

    return tuple(platform_trajectory_names())


def _arm_names() -> tuple[str, ...]:
    from pa10_controllers import trajectory_names

    return tuple(trajectory_names())


def _split(platform: str) -> str:
    return "train" if platform in TRAIN_PLATFORMS else "heldout"


def _controller_rows(block: Block) -> tuple[dict[str, list[float]], dict[str, str]]:
    rows: dict[str, list[float]] = {}
    labels: dict[str, str] = {}
    for label, values in block.rows:
        name = _canonical(label)
        if name in rows:
            raise ExtractError(f"Table {block.caption_number}: {label!r} twice ({name})")
        rows[name] = [float(v) for v in values]
        if name != label:
            labels[name] = label
    return rows, labels


def appendix_e(blocks: list[Block]) -> dict[str, dict]:
    tables: dict[str, dict] = {}
    caption = re.compile(r"platform trajectory: (.*), PA10 trajectory: (.*)\.$")
    for block in blocks:
        if not block.caption_number.startswith("E."):
            continue
        m = caption.search(block.caption.replace("\\_", "_"))
        if m is None:
            raise ExtractError(f"Table {block.caption_number}: caption not understood: {block.caption!r}")
        printed_platform, arm = m.group(1).strip(), m.group(2).strip()
        platform = CAPTION_PLATFORM_FIX.get(printed_platform, printed_platform)
        if platform not in _platform_names() or arm not in _arm_names():
            raise ExtractError(f"Table {block.caption_number}: unknown platform {platform!r} or arm {arm!r}")
        rows, labels = _controller_rows(block)
        tables[block.caption_number] = {
            "kind": "angle_wmise", "source": "Appendix E", "platform": platform, "arm": arm,
            "split": _split(platform), "caption": block.caption.replace("\\_", "_"),
            "caption_line": block.caption_line, "first_line": block.first_line,
            **({"printed_platform": printed_platform} if printed_platform != platform else {}),
            "rows": rows, **({"thesis_labels": labels} if labels else {}),
        }
    return tables


def appendix_f_repeats_e(blocks: list[Block], e_tables: dict[str, dict]) -> list[str]:
    """The F tables that equal the E table of the same number cell for cell (the erratum)."""
    same = []
    for block in blocks:
        if not block.caption_number.startswith("F."):
            continue
        e = e_tables.get("E." + block.caption_number[2:])
        rows, _ = _controller_rows(block)
        if e is None or rows != e["rows"]:
            raise ExtractError(f"Table {block.caption_number} differs from its E table: the erratum "
                               f"'Appendix F repeats Appendix E' no longer holds; revise the parser")
        same.append(block.caption_number)
    return same


def tables_7(blocks: list[Block]) -> dict[str, dict]:
    tables: dict[str, dict] = {}
    caption = re.compile(r"experiment: PA10: (\w+), PLAT: (.*)\.$")
    for block in blocks:
        if not block.caption_number.startswith("7."):
            continue
        m = caption.search(block.caption)
        if m is None or m.group(2).strip() not in PLATFORM_WORDS:
            raise ExtractError(f"Table {block.caption_number}: caption not understood: {block.caption!r}")
        arm, platform = m.group(1), PLATFORM_WORDS[m.group(2).strip()]
        rows = {label: [float(v) for v in values] for label, values in block.rows}
        if tuple(rows) != MODEL_VARIANTS:
            raise ExtractError(f"Table {block.caption_number}: rows {tuple(rows)} are not {MODEL_VARIANTS}")
        tables[block.caption_number] = {
            "kind": "torque_wmise", "source": "Table " + block.caption_number, "platform": platform,
            "arm": arm, "split": _split(platform), "caption": block.caption,
            "caption_line": block.caption_line, "first_line": block.first_line, "rows": rows,
        }
    return tables


def _log_distance(a: dict[str, list[float]], b: dict[str, list[float]]) -> float:
    """Mean |log10| difference over the cells two tables share."""
    total, count = 0.0, 0
    for name, values in a.items():
        if name in b:
            for x, y in zip(values, b[name]):
                total += abs(math.log10(x / y))
                count += 1
    return total / count if count else math.inf


def chapter_5(blocks: list[Block], e_tables: dict[str, dict]) -> dict[str, dict]:
    """Tables 5.5-5.10 assigned BY CONTENT (the captions are recorded and compared):

    - metric: WMCNR tables hold ratios of order 1e-3..10 (max > 0.1); WMISE tables never exceed 0.02;
    - asinestep: the only WMISE table without the PA10 velocity row (section 5.2.2: "the PA10
      velocity controller has been excluded from this analysis");
    - sine vs ssine: the WMISE table closer (mean |log10| over shared cells) to E.1 (zero, sine) is
      sine, the other ssine (the fixed-base experiments of chapter 5 and of Appendix E differ, but
      E1's sine error is ~4x its ssine error in both);
    - a WMCNR table belongs to the WMISE table it follows (same rows, discussed as a pair).
    """
    chapter = [b for b in blocks if b.caption_number.startswith("5.")]
    if [b.caption_number for b in chapter] != ["5.5", "5.6", "5.7", "5.8", "5.9", "5.10"]:
        raise ExtractError(f"chapter 5 tables: {[b.caption_number for b in chapter]}")
    parsed = []
    for block in chapter:
        rows, labels = _controller_rows(block)
        peak = max(v for values in rows.values() for v in values)
        parsed.append((block, rows, labels, "wmcnr" if peak > 0.1 else "angle_wmise"))
    wmise = [p for p in parsed if p[3] == "angle_wmise"]
    if len(wmise) != 3:
        raise ExtractError(f"chapter 5: {len(wmise)} WMISE-like tables, expected 3")
    asine = [p for p in wmise if "PA10_vel" not in p[1]]
    if len(asine) != 1:
        raise ExtractError("chapter 5: expected exactly one WMISE table without PA10 velocity (asinestep)")
    rest = [p for p in wmise if p is not asine[0]]
    d = [_log_distance(p[1], e_tables["E.1"]["rows"]) - _log_distance(p[1], e_tables["E.2"]["rows"])
         for p in rest]
    sine, ssine = (rest[0], rest[1]) if d[0] < d[1] else (rest[1], rest[0])
    arm_of = {id(asine[0][0]): "asinestep", id(sine[0]): "sine", id(ssine[0]): "ssine"}
    tables: dict[str, dict] = {}
    previous_arm = None
    for block, rows, labels, kind in parsed:
        if kind == "angle_wmise":
            arm = arm_of[id(block)]
            why = {"asinestep": "the WMISE table without the PA10 velocity row",
                   "sine": "WMISE table closest to E.1 (zero, sine)",
                   "ssine": "WMISE table closest to E.2 (zero, ssine)"}[arm]
        else:
            if previous_arm is None:
                raise ExtractError(f"Table {block.caption_number}: WMCNR table before any WMISE table")
            arm, why = previous_arm, "WMCNR table following the WMISE table of the same trajectory"
        previous_arm = arm
        printed = "high to low frequency" if "High to low" in block.caption else "weighted mise"
        caption_kind = "wmcnr" if printed == "high to low frequency" else "angle_wmise"
        caption_arm = block.caption.rsplit("trajectory:", 1)[1].strip(" .")
        tables[block.caption_number] = {
            "kind": kind, "source": "Table " + block.caption_number, "platform": "zero", "arm": arm,
            "split": _split("zero"), "caption": block.caption, "caption_line": block.caption_line,
            "first_line": block.first_line, "assigned_by": why,
            "caption_agrees": caption_kind == kind and caption_arm == arm,
            "rows": rows, **({"thesis_labels": labels} if labels else {}),
        }
    return tables


def table_8_2(lines: list[str]) -> dict:
    for i, line in enumerate(lines):
        if line.startswith("Table 8.2:"):
            break
    else:
        raise ExtractError("Table 8.2 not found")
    j = i - 1
    while not lines[j].strip():
        j -= 1
    rows = {}
    while lines[j].strip() and lines[j].split("\t")[0] in JOINTS:
        cells = lines[j].split("\t")
        rows[cells[0]] = [float(cells[1]), float(cells[2]), float(cells[3].strip().rstrip("%"))]
        j -= 1
    if tuple(sorted(rows, key=JOINTS.index)) != JOINTS:
        raise ExtractError(f"Table 8.2: rows {sorted(rows)}")
    return {
        "kind": "reference_velocity", "source": "Table 8.2", "arm": "sine", "caption": lines[i].strip(),
        "caption_line": i + 1, "columns": ["max_abs_qd_radps", "rated_radps", "percent_of_rated"],
        "rows": {jn: rows[jn] for jn in JOINTS},
        "note": ("E1's printed 1.010 rad/s is R3 omega3 = 0.7 * 2 pi / 4 = 1.0996 rad/s with two digits "
                 "swapped: the row's own 55 % is 1.0996 / 2.00; every other row equals R_i omega_i "
                 "(eq. 5.25, Table 5.3) to the printed digits. The printed value is kept here."),
    }


ERRATA = [
    ("captions-follow-tables",
     "Every table's caption is the first 'Table X.Y:' line after its block (Appendix E: first block "
     "right after the introduction, last caption E.14 right before the Appendix F heading). Reading "
     "captions as preceding their tables would shift every table by one."),
    ("appendix-f-repeats-e",
     "Every Appendix F table of the extracted text equals the Appendix E table of the same number "
     "cell for cell (checked by this parser for {f_tables}); Appendix F gives no WMCNR numbers and is "
     "not stored. WMCNR evidence: Tables 5.6, 5.8, 5.10 and the text of section 8.4.2."),
    ("sin_r1p2pi2",
     "Appendix E captions write sin_r1p2pi2; chapter 8 and the project call that motion "
     "sin_r1p2_pi2 (roll + pitch sin, different periods, eq. 6.3)."),
    ("sin_r2p2",
     "Tables 7.5/7.6's roll + pitch sin with equal periods (eq. 6.2) has no thesis abbreviation; "
     "cuesim_bridge calls it sin_r2p2. It is not one of the issue's training motions, so it is held out."),
    ("table-7.12-header",
     "Table 7.12's header prints '<b>S</b> 1' for S1 (HTML from the PDF extraction), stripped."),
    ("chapter-5-by-content",
     "Tables 5.5-5.10 are assigned by content (see each table's assigned_by) and the printed caption "
     "is compared (caption_agrees). With captions read after their tables, all six agree."),
    ("chapter-5-labels",
     "Chapter 5 spells controllers 'PD+gravity', 'PD+grav+frict', 'Wen-Bayard', 'Wen-B (no C+C)', "
     "'Slotine-Li', 'S-Li (no C+C)', 'linearisation', 'lin (no C+C)', 'PA10 velocity'; they are stored "
     "under pa10_controllers.canonical_name (thesis_labels keeps the printed spelling)."),
    ("table-8.2-e1",
     "Table 8.2 prints E1's peak reference velocity as 1.010 rad/s; eq. 5.25 with Table 5.3 gives "
     "0.7 * 2 pi / 4 = 1.0996 rad/s, and the row's 55 % of 2.00 rad/s agrees with 1.0996: a digit swap."),
]


def build(seed: Path) -> tuple[dict, str]:
    raw = seed.read_bytes()
    lines = raw.decode("utf-8").splitlines()
    blocks = read_blocks(lines)
    e_tables = appendix_e(blocks)
    if sorted(e_tables, key=lambda k: int(k[2:])) != [f"E.{n}" for n in range(1, 15)]:
        raise ExtractError(f"Appendix E tables found: {sorted(e_tables)}")
    f_tables = appendix_f_repeats_e(blocks, e_tables)
    t7 = tables_7(blocks)
    if list(t7) != [f"7.{n}" for n in range(1, 13)]:
        raise ExtractError(f"Tables 7.x found: {list(t7)}")
    ch5 = chapter_5(blocks, e_tables)
    data = {
        "format": FORMAT,
        "source": {
            "thesis": ("Wronka, C. (2010), Modelling and control of a robotic manipulator subject to "
                       "base disturbances, PhD thesis, Heriot-Watt University"),
            "file": seed.name,
            "sha256": hashlib.sha256(raw).hexdigest(),
            "generator": "src/pa10_fidelity/tools/extract_thesis_tables.py",
        },
        "joints": list(JOINTS),
        "splits": {"train": list(TRAIN_PLATFORMS), "rule": (
            "issue 12: training = platform motions zero, sin_r2p0, sin_r0p2 (Tables E.1-E.6, 7.1-7.4, "
            "and chapter 5's fixed base); every other motion is held out")},
        "errata": [{"id": k, "text": t.format(f_tables=", ".join(f_tables))} for k, t in ERRATA],
        "tables": {**e_tables, **t7, **ch5, "8.2": table_8_2(lines)},
    }
    return data, _render(data, len(f_tables))


def _render(data: dict, f_count: int) -> str:
    counts = {k: sum(len(v) for v in t["rows"].values()) for k, t in data["tables"].items()}
    header = [
        "# GENERATED by src/pa10_fidelity/tools/extract_thesis_tables.py -- do not edit by hand.",
        "# The real PA10-6CE's measurements in Wronka (2010), parsed once from the extracted thesis text",
        f"# {data['source']['file']} (sha256 {data['source']['sha256']}).",
        "# Every number is the value the thesis prints and lives under its table number (tables: E.1-E.14,",
        "# 7.1-7.12, 5.5-5.10, 8.2). Names: platform motions of cuesim_bridge, arm trajectories of",
        "# pa10_controllers, controllers under pa10_controllers.canonical_name.",
        f"# Cells: Appendix E {sum(c for k, c in counts.items() if k.startswith('E.'))}, Tables 7.x "
        f"{sum(c for k, c in counts.items() if k.startswith('7.'))}, chapter 5 "
        f"{sum(c for k, c in counts.items() if k.startswith('5.'))}, Table 8.2 {counts['8.2']}.",
        f"# Errata applied (details under errata:): {', '.join(e['id'] for e in data['errata'])};",
        f"# Appendix F ({f_count} tables) equals Appendix E cell for cell and is not stored.",
        "",
    ]
    body = yaml.safe_dump(data, sort_keys=False, width=1000, default_flow_style=None, allow_unicode=True)
    return "\n".join(header) + body


EXPECTED_ROWS = {"E": 39, "7": 5, "5.5": 10, "5.6": 10, "5.7": 11, "5.8": 11, "5.9": 11, "5.10": 11, "8.2": 6}


def validate(data: dict) -> dict[str, int]:
    """Counts per table, no missing cell, every value positive and finite; {table: cells}."""
    tables = data["tables"]
    e_order = list(tables["E.1"]["rows"])
    counts = {}
    for number, table in tables.items():
        want = EXPECTED_ROWS.get(number, EXPECTED_ROWS.get(number.split(".")[0]))
        if len(table["rows"]) != want:
            raise ExtractError(f"Table {number}: {len(table['rows'])} rows, expected {want}")
        if number.startswith("E.") and list(table["rows"]) != e_order:
            raise ExtractError(f"Table {number}: controller rows differ from E.1's")
        for label, values in table["rows"].items():
            width = len(table.get("columns", JOINTS))
            if len(values) != width or not all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in values):
                raise ExtractError(f"Table {number} {label}: {values} (expected {width} positive finite numbers)")
        counts[number] = sum(len(v) for v in table["rows"].values())
    if sum(c for k, c in counts.items() if k.startswith("E.")) != 3276:
        raise ExtractError("Appendix E does not have 3276 cells")
    return counts


def _verify(text: str, data: dict) -> None:
    """Reload the YAML: every cell must come back as the float of its printed digits."""
    loaded = yaml.safe_load(text)
    for number, table in data["tables"].items():
        for label, values in table["rows"].items():
            back = loaded["tables"][number]["rows"][label]
            if list(values) != [float(v) for v in back] or not all(isinstance(v, float) for v in back):
                raise ExtractError(f"Table {number} {label}: YAML round trip changed {values} to {back}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("seed", nargs="?", type=Path, default=DEFAULT_SEED)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--check", action="store_true", help="compare with --out, write nothing")
    args = parser.parse_args(argv)
    try:
        data, text = build(args.seed)
        counts = validate(data)
        _verify(text, data)
    except (OSError, UnicodeDecodeError, ExtractError) as error:
        print(f"extract_thesis_tables: {error}", file=sys.stderr)
        return 2
    if args.check:
        same = args.out.exists() and args.out.read_text() == text
        print(f"{args.out}: {'up to date' if same else 'DIFFERS from the seed parse'}")
        return 0 if same else 1
    args.out.write_text(text)
    print(f"wrote {args.out}: " + ", ".join(f"{k} {c}" for k, c in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
