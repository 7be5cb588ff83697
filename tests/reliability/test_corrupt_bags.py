"""Corrupt bags into `pa10 analyze` and `pa10 bag info`: truncations, bit flips, garbage ranges,
damaged metadata, and bags whose bytes are sound but whose content is not (late, wall-clock,
repeated or out-of-order stamps, a killed run, NaN values).

Each case must be REFUSED (exit != 0, one line) or SURVIVE: `pa10 analyze` may exit 0 only with
the clean bag's numbers, or with its rows flagged (incomplete, stamps left out) and a warning on
stderr; never a traceback, never a silently wrong number. `pa10 bag info` may describe a damaged
bag (exit 0) but never with a traceback."""
from __future__ import annotations

import dataclasses
import json
import random
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from pa10_metrics.run import RunData, write_run_bag
from pa10_metrics.synthetic import synthetic_run

from .harness import judge, run

SEED = 14
CONFIG = {"controller": "PD", "platform": "zero", "arm": "sine", "seed": 3, "duration": 0.998}
TRUNCATIONS = 16
BIT_FLIPS = 40
GARBAGE_RANGES = 8


def _run(run: RunData) -> RunData:
    """The synthetic run under CONFIG, without the sensor streams (a clean, complete run)."""
    return dataclasses.replace(run, name="clean", config=CONFIG, gravity_stamp_s=None, gravity_estimate=None,
                               imu_stamp_s=None, imu_acceleration=None)


def _changed(run: RunData, **changes) -> RunData:
    return RunData(**{**run.__dict__, **changes})


def _semantic_runs(clean: RunData) -> dict[str, RunData]:
    n = clean.state_stamp_s.size
    late = _changed(clean, command_stamp_s=np.append(clean.command_stamp_s, 3600.0),
                    command_torque=np.vstack([clean.command_torque, 5 * clean.command_torque[-1:]]))
    wall = _changed(clean, command_stamp_s=np.append(clean.command_stamp_s, 1.76e9),
                    command_torque=np.vstack([clean.command_torque, clean.command_torque[-1:]]))
    repeated = _changed(clean, command_stamp_s=np.sort(np.concatenate([clean.command_stamp_s,
                                                                       clean.command_stamp_s[::7]])),
                        command_torque=np.repeat(clean.command_torque, [2 if k % 7 == 0 else 1 for k in range(n)],
                                                 axis=0) * 1.0)
    cut = 381  # 76 % of the states, as the killed run (762 of 1001)
    killed = _changed(clean, **{name: getattr(clean, name)[:cut] for name in (
        "state_stamp_s", "position", "velocity", "applied_torque", "reference_stamp_s", "reference_position",
        "reference_velocity", "command_stamp_s", "command_torque")})
    gap = np.ones(n, dtype=bool)
    gap[300:340] = False
    dropped = _changed(clean, reference_stamp_s=clean.reference_stamp_s[gap],
                       reference_position=clean.reference_position[gap],
                       reference_velocity=clean.reference_velocity[gap])
    nan = clean.position.copy()
    nan[250, 2] = np.nan
    return {"late": late, "wall_clock": wall, "repeated": repeated, "killed": killed, "dropped": dropped,
            "nan": _changed(clean, position=nan)}


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("corrupt")
    clean = _run(synthetic_run(1.0, seed=3))
    write_run_bag(root / "clean", clean)
    rng = random.Random(SEED)
    mcap = next((root / "clean").glob("*.mcap"))
    data = mcap.read_bytes()
    variants: dict[str, Path] = {}

    def variant(name: str, mcap_bytes: bytes | None = None, metadata: str | None = None) -> None:
        target = root / name
        shutil.copytree(root / "clean", target)
        if mcap_bytes is not None:
            (target / mcap.name).write_bytes(mcap_bytes)
        if metadata is not None:
            (target / "metadata.yaml").write_text(metadata)
        variants[name] = target

    for k, cut in enumerate([0, 1, 8, 31, len(data) // 2, len(data) - 1]
                            + [rng.randrange(len(data)) for _ in range(TRUNCATIONS - 6)]):
        variant(f"truncated{k}_{cut}", data[:cut])
    for k in range(BIT_FLIPS):
        flipped = bytearray(data)
        position = rng.randrange(len(data))
        flipped[position] ^= 1 << rng.randrange(8)
        variant(f"flip{k}_{position}", bytes(flipped))
    for k in range(GARBAGE_RANGES):
        garbled = bytearray(data)
        start = rng.randrange(len(data) - 64)
        garbled[start:start + 64] = bytes(rng.randrange(256) for _ in range(64))
        variant(f"garbage{k}_{start}", bytes(garbled))
    metadata = (root / "clean" / "metadata.yaml").read_text()
    info = yaml.safe_load(metadata)
    doubled = json.loads(json.dumps(info))
    for topic in doubled["rosbag2_bagfile_information"]["topics_with_message_count"]:
        topic["message_count"] *= 2
    for name, text in {"meta_empty": "", "meta_garbage": "\x00\xff\x13 not: [yaml", "meta_half": metadata[:len(metadata) // 2],
                       "meta_list": "- 1\n- 2\n", "meta_counts": yaml.safe_dump(doubled),
                       "meta_version": metadata.replace("version: 9", "version: 99")}.items():
        variant(name, metadata=text)
    variant("meta_missing")
    (variants["meta_missing"] / "metadata.yaml").unlink()
    variant("mcap_missing")
    (variants["mcap_missing"] / mcap.name).unlink()
    variant("mcap_is_dir")
    (variants["mcap_is_dir"] / mcap.name).unlink()
    (variants["mcap_is_dir"] / mcap.name).mkdir()
    for name, semantic in _semantic_runs(clean).items():
        write_run_bag(root / name, semantic)
        variants[name] = root / name
    return root / "clean", variants


def _numbers(outcome) -> list[tuple[float, float]]:
    return [(row["wmise"], row["wmcnr"]) for row in json.loads(outcome.out)]


def test_corrupt_bags_are_refused_or_flagged_never_silently_wrong(bags):
    clean, variants = bags
    reference = run(["analyze", str(clean), "--format", "json"])
    assert reference.status == 0, reference.err
    clean_numbers = _numbers(reference)

    def right_or_flagged(outcome) -> bool:
        rows = json.loads(outcome.out)
        if _numbers(outcome) == clean_numbers:
            return True
        flagged = not rows[0]["complete"] or rows[0]["rejected_stamps"] or rows[0]["duplicate_messages"]
        return bool(flagged) and "pa10 analyze: warning:" in outcome.err

    verdicts = {}
    for name, path in variants.items():
        analysed = run(["analyze", str(path), "--format", "json"])
        verdicts[name] = judge("corrupt bag: analyze", analysed, may_succeed=True, check_success=right_or_flagged)
        judge("corrupt bag: bag info", run(["bag", "info", str(path)]), may_succeed=True)
    assert "FAILED" not in verdicts.values(), {k: v for k, v in verdicts.items() if v == "FAILED"}
    # the content faults are each caught: left out and flagged, or refused
    for name in ("late", "wall_clock", "repeated", "killed", "dropped"):
        assert verdicts[name] in ("SURVIVED", "REFUSED"), name
    assert verdicts["nan"] == "REFUSED"


def test_markdown_and_csv_of_a_killed_run_say_so(bags):
    _, variants = bags
    markdown = run(["analyze", str(variants["killed"])])
    assert markdown.status == 0 and f"| {variants['killed']} | PD | 381 | 500 | NO |" in markdown.out
    assert "381 of 500 samples, INCOMPLETE" in markdown.err
    table = run(["analyze", str(variants["killed"]), "--format", "csv"])
    assert table.out.splitlines()[1].endswith(",381,500,false")
