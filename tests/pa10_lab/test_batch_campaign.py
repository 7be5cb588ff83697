"""Campaigns in batches (the default) give the rows of the per-run path; batches, options, failures."""
import dataclasses

import numpy as np
import pytest

from pa10_bringup.cli import main
from pa10_lab import batch, campaign
from pa10_lab.batch import run_bytes
from pa10_lab.campaign import make_batches, make_matrix, rows_of, run_campaign
from pa10_lab.lab import ExperimentConfig, ExperimentError

pytestmark = pytest.mark.parallel


def key(rows):
    return [(r.run, r.joint, r.wmise, r.wmcnr, r.samples) for r in rows]


def test_a_batched_campaign_gives_the_rows_of_the_per_run_path_on_one_and_two_processes():
    configs = make_matrix(["PD", "PA10_vel", "W-B_FULL_s_acc"], ["zero", "sin_r0p2"], ["sine", "ssine"], 0.4, 1)
    configs.append(dataclasses.replace(configs[0], duration_s=0.2, name="short"))
    per_run = rows_of(run_campaign(configs, jobs=1, progress=False, per_run=True))
    for jobs, size in ((1, 5), (2, 80)):
        batched = rows_of(run_campaign(configs, jobs=jobs, progress=False, batch_size=size))
        assert len(batched) == len(per_run) == 6 * len(configs)
        for mine, theirs in zip(key(batched), key(per_run)):
            assert mine[:2] == theirs[:2] and mine[4] == theirs[4]
            assert mine[2] == pytest.approx(theirs[2], rel=1e-9) and mine[3] == pytest.approx(theirs[3], rel=1e-9)


def test_batches_group_by_duration_and_platform_balance_over_the_processes_and_respect_memory():
    configs = make_matrix(["PD", "PID", "grv_frc_PD"], ["zero", "sin_r0p2"], ["sine", "ssine"], 0.5, 0)
    configs += make_matrix(["PD"], ["zero"], ["sine"], 1.0, 0)
    batches = make_batches(configs, batch_size=5, jobs=2)
    assert sorted(i for b in batches for i in b) == list(range(len(configs)))
    for b in batches:
        assert len({configs[i].duration_s for i in b}) == 1 and len(b) <= 5
    short = [b for b in batches if configs[b[0]].duration_s == 0.5]
    assert len(short) % 2 == 0 and max(map(len, short)) - min(map(len, short)) <= 1   # 12 runs: 4 x 3
    assert [configs[i].platform for b in short for i in b] == sorted(c.platform for c in configs[:12])
    one = run_bytes(configs[0])
    tight = make_batches(configs[:12], batch_size=80, jobs=1, memory_limit_bytes=3 * one)
    assert max(map(len, tight)) <= 3
    with pytest.raises(ExperimentError, match="one run of 0.5 s needs about"):
        make_batches(configs, memory_limit_bytes=one // 2)


def test_a_run_that_fails_in_a_batch_is_an_outcome_with_its_reason_and_the_others_have_rows(monkeypatch):
    original = batch.arm_plant

    def plant(config, model):
        made = original(config, model)
        if config.controller == "PID":
            step = made.step

            def step_to_nan(command, base=None, dt=0.002):
                m = step(command, base, dt)
                m.position[0] = np.nan
                return m
            made.step = step_to_nan
        return made

    monkeypatch.setattr(batch, "arm_plant", plant)
    configs = make_matrix(["PD", "PID", "grv_frc_PD"], ["zero"], ["sine"], 0.3, 0)
    outcomes = run_campaign(configs, jobs=1, progress=False, engine="reference")   # its plants step the ArmPlants
    assert [o.error for o in outcomes] == ["", "non-finite arm state at t = 0.002 s (cycle 1)", ""]
    assert [len(o.rows) for o in outcomes] == [6, 0, 6]


@pytest.mark.parametrize("argv, message", [
    (["--batch-size", "0"], "argument --batch-size: must be >= 1, got 0"),
    (["--batch-memory", "lots"], "argument --batch-memory: not an integer: 'lots'"),
    (["--per-run", "--batch-size", "4"], "--per-run runs each run alone: it takes no --batch-size"),
    (["--engine", "numba"], "argument --engine: invalid choice: 'numba'"),
    (["--batch-memory", "1"], "over the batch memory limit of 1 MiB"),
])
def test_bad_batch_options_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    args = ["campaign", "--controllers", "PD", "--platforms", "zero", "--arms", "sine", "--duration", "20",
            "--out", str(tmp_path / "out"), "--no-progress", *argv]
    try:
        status = main(args)
    except SystemExit as exit_:   # argparse's refusal of a bad value
        status = exit_.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_the_verb_runs_batches_and_per_run_to_the_same_results(tmp_path):
    common = ["campaign", "--controllers", "PD,grv_frc_PD_s_rp", "--platforms", "sin_r2p0", "--arms", "sine",
              "--duration", "0.3", "--jobs", "1", "--no-progress", "--no-plots"]
    assert main([*common, "--out", str(tmp_path / "b"), "--batch-size", "2", "--batch-memory", "64",
                 "--engine", "vectorised"]) == 0
    assert main([*common, "--out", str(tmp_path / "p"), "--per-run"]) == 0
    batched = (tmp_path / "b" / "results.csv").read_text().splitlines()
    alone = (tmp_path / "p" / "results.csv").read_text().splitlines()
    assert batched[0] == alone[0] and len(batched) == len(alone) == 13
    for mine, theirs in zip(batched[1:], alone[1:]):
        a, b = mine.split(","), theirs.split(",")
        assert a[:4] == b[:4]
        assert float(a[4]) == pytest.approx(float(b[4]), rel=1e-9)


def test_the_default_is_batched():
    configs = [ExperimentConfig(controller="PD", duration_s=0.1)]
    assert campaign.make_batches(configs) == [[0]]
    assert run_campaign.__kwdefaults__["per_run"] is False


def test_the_campaign_help_states_the_library_defaults():
    import argparse

    from pa10_bringup.verbs import campaign as verb
    from pa10_lab.batch import DEFAULT_MEMORY_LIMIT_BYTES
    from pa10_lab.campaign import DEFAULT_BATCH_SIZE

    parser = argparse.ArgumentParser()
    verb.register(parser)
    text = parser.format_help()
    assert f"(default {DEFAULT_BATCH_SIZE}:" in text and f"(default {DEFAULT_MEMORY_LIMIT_BYTES >> 20}:" in " ".join(text.split())
