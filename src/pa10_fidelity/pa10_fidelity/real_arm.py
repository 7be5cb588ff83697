"""The real PA10-6CE's measurements of Wronka (2010), loaded from data/real_arm.yaml.

    from pa10_fidelity.real_arm import load
    data = load()
    data.value("E.1", "PD", "S2")                  # 2.76e-4: angle WMISE, zero / sine
    data.appendix_e_table("sin_r0p2", "ssine")     # Table E.6
    data.table("7.1").value("no platform", "S1")   # torque WMISE, model variant row

The data file is generated once from the thesis text by tools/extract_thesis_tables.py; its header
says where the numbers came from and which errata of the extracted text were applied. Tables are
keyed by number ("E.1".."E.14", "7.1".."7.12", "5.5".."5.10", "8.2"); controller rows by
pa10_controllers.canonical_name (thesis spellings such as "Wen-Bayard" are accepted on lookup);
Tables 7.x rows by the thesis' model variants ("full model", "no mPF", ...).
"""
from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from types import MappingProxyType
from typing import Any

import yaml

from .errors import DataFileError, UnknownNameError

JOINTS: tuple[str, ...] = ("S1", "S2", "E1", "E2", "W1", "W2")
KINDS: tuple[str, ...] = ("angle_wmise", "torque_wmise", "wmcnr", "reference_velocity")
SPLITS: tuple[str, ...] = ("train", "heldout")
FORMAT = "pa10_fidelity.real_arm/1"
DATA_FILE = "data/real_arm.yaml"


def _unknown(kind: str, name: object, valid: tuple[str, ...] | list[str]) -> UnknownNameError:
    return UnknownNameError(f"unknown {kind} {name!r}; valid: {', '.join(valid)}")


def joint_index(joint: str) -> int:
    """Index 0..5 of a joint name S1..W2 (UnknownNameError listing the valid names otherwise)."""
    if joint not in JOINTS:
        raise _unknown("joint", joint, JOINTS)
    return JOINTS.index(joint)


def _canonical_controller(name: str) -> str | None:
    try:
        from pa10_controllers import canonical_name
    except ImportError:  # pragma: no cover - the library ships with the project
        return None
    try:
        return str(canonical_name(name))
    except ValueError:
        return None


@dataclass(frozen=True)
class Erratum:
    """One correction or reading of the extracted text the parser applied."""

    id: str
    text: str


@dataclass(frozen=True)
class Table:
    """One table of the thesis: rows (controller or model variant) x columns (joints, or Table 8.2's)."""

    number: str
    kind: str
    source: str
    arm: str
    caption: str
    caption_line: int
    rows: Mapping[str, tuple[float, ...]]
    columns: tuple[str, ...] = JOINTS
    platform: str | None = None
    split: str | None = None
    thesis_labels: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    assigned_by: str | None = None
    note: str | None = None

    @property
    def row_names(self) -> tuple[str, ...]:
        return tuple(self.rows)

    @property
    def cell_count(self) -> int:
        return sum(len(v) for v in self.rows.values())

    def _row_key(self, row: str) -> str:
        if row in self.rows:
            return row
        canonical = _canonical_controller(row) if isinstance(row, str) else None
        if canonical is not None and canonical in self.rows:
            return canonical
        raise _unknown(f"row of Table {self.number}", row, self.row_names)

    def row(self, row: str) -> tuple[float, ...]:
        """The row's values in column order (a controller by canonical name or thesis spelling)."""
        return self.rows[self._row_key(row)]

    def value(self, row: str, column: str) -> float:
        """One cell: row (controller / model variant / Table 8.2 joint), column (joint / Table 8.2 column)."""
        values = self.row(row)
        if column not in self.columns:
            raise _unknown(f"column of Table {self.number}", column, self.columns)
        return values[self.columns.index(column)]

    def label(self, row: str) -> str:
        """The row's spelling in the thesis."""
        key = self._row_key(row)
        return self.thesis_labels.get(key, key)


@dataclass(frozen=True)
class Cell:
    """One number of a joint-column table, with where it lives."""

    table: str
    platform: str | None
    arm: str
    row: str
    joint: str
    value: float


@dataclass(frozen=True)
class RealArmData:
    """Every table of the data file, the errata applied, and where the numbers came from."""

    tables: Mapping[str, Table]
    errata: tuple[Erratum, ...]
    source: Mapping[str, str]
    train_platforms: tuple[str, ...]

    @property
    def table_numbers(self) -> tuple[str, ...]:
        return tuple(self.tables)

    def table(self, number: str) -> Table:
        """A table by number: "E.1", "Table E.1", "e.1", "7.12", "5.9", "8.2"."""
        key = number.strip() if isinstance(number, str) else number
        if isinstance(key, str):
            if key.lower().startswith("table "):
                key = key[6:].strip()
            key = key.upper()
        if key not in self.tables:
            raise _unknown("table", number, self.table_numbers)
        return self.tables[key]

    def value(self, table: str, row: str, joint: str) -> float:
        """One cell by (table, row, joint), e.g. value("E.1", "PD", "S2")."""
        return self.table(table).value(row, joint)

    def tables_of(self, kind: str, split: str | None = None) -> tuple[Table, ...]:
        """Tables of one kind (angle_wmise, torque_wmise, wmcnr, reference_velocity), optionally one split."""
        if kind not in KINDS:
            raise _unknown("table kind", kind, KINDS)
        if split is not None and split not in SPLITS:
            raise _unknown("split", split, SPLITS)
        return tuple(t for t in self.tables.values()
                     if t.kind == kind and (split is None or t.split == split))

    def appendix_e(self, split: str | None = None) -> tuple[Table, ...]:
        """Tables E.1-E.14 in order (optionally only the training or the held-out ones)."""
        return tuple(t for t in self.tables_of("angle_wmise", split) if t.number.startswith("E."))

    def appendix_e_table(self, platform: str, arm: str) -> Table:
        """The Appendix E table of a platform motion and arm trajectory."""
        tables = self.appendix_e()
        for t in tables:
            if t.platform == platform and t.arm == arm:
                return t
        platforms = tuple(dict.fromkeys(t.platform or "" for t in tables))
        arms = tuple(dict.fromkeys(t.arm for t in tables))
        if platform not in platforms:
            raise _unknown("Appendix E platform motion", platform, platforms)
        raise _unknown("Appendix E arm trajectory", arm, arms)

    @property
    def appendix_e_controllers(self) -> tuple[str, ...]:
        """The 39 controller rows of Appendix E (canonical names, thesis order)."""
        return self.appendix_e()[0].row_names

    def cells(self, tables: tuple[Table, ...] | None = None) -> Iterator[Cell]:
        """Every cell of the given joint-column tables (default: Appendix E)."""
        for t in self.appendix_e() if tables is None else tables:
            if t.columns != JOINTS:
                raise DataFileError(f"Table {t.number} has no joint columns")
            for row, values in t.rows.items():
                for joint, value in zip(JOINTS, values):
                    yield Cell(t.number, t.platform, t.arm, row, joint, value)


def _table(number: str, raw: Mapping[str, Any]) -> Table:
    columns = tuple(raw.get("columns", JOINTS))
    rows = {}
    for name, values in raw["rows"].items():
        if len(values) != len(columns) or not all(isinstance(v, float) for v in values):
            raise DataFileError(f"{DATA_FILE}: Table {number} row {name!r}: expected {len(columns)} floats")
        rows[str(name)] = tuple(values)
    if raw.get("kind") not in KINDS:
        raise DataFileError(f"{DATA_FILE}: Table {number}: kind {raw.get('kind')!r}")
    return Table(number=number, kind=raw["kind"], source=raw["source"], arm=raw["arm"],
                 caption=raw["caption"], caption_line=int(raw["caption_line"]),
                 rows=MappingProxyType(rows), columns=columns, platform=raw.get("platform"),
                 split=raw.get("split"), thesis_labels=MappingProxyType(dict(raw.get("thesis_labels", {}))),
                 assigned_by=raw.get("assigned_by"), note=raw.get("note"))


def parse(text: str) -> RealArmData:
    """RealArmData of the data file's text (DataFileError when its layout is wrong)."""
    try:
        raw = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        if not isinstance(raw, dict) or raw.get("format") != FORMAT:
            raise DataFileError(f"{DATA_FILE}: not a {FORMAT} file")
        tables = {str(k): _table(str(k), v) for k, v in raw["tables"].items()}
        errata = tuple(Erratum(e["id"], e["text"]) for e in raw["errata"])
        return RealArmData(MappingProxyType(tables), errata, MappingProxyType(dict(raw["source"])),
                           tuple(raw["splits"]["train"]))
    except (yaml.YAMLError, KeyError, TypeError, AttributeError) as error:
        raise DataFileError(f"{DATA_FILE}: bad layout ({type(error).__name__}: {error})") from None


@lru_cache(maxsize=1)
def load() -> RealArmData:
    """The packaged data file (read and checked once per process)."""
    try:
        text = resources.files("pa10_fidelity").joinpath(DATA_FILE).read_text()
    except OSError as error:
        raise DataFileError(f"{DATA_FILE}: cannot read ({error})") from None
    return parse(text)
