"""src/pa10_fidelity/tools/probe_effects.py: the probe of a candidate plant effect runs and refuses
an unknown effect (it wraps ArmPlant.step in its own process only, so it runs as a subprocess)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel

TOOL = Path(__file__).resolve().parents[2] / "src" / "pa10_fidelity" / "tools" / "probe_effects.py"


def _probe(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOL), "--table", "E.1", "--duration", "0.2", *args],
                          capture_output=True, text=True, timeout=300)


def test_the_probe_prints_the_log_ratio_of_every_joint_per_controller():
    done = _probe("--effect", "delay", "--size", "1.0")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert [line.split()[1] for line in lines] == ["PD", "grv_frc_PD", "W-B_FULL_s_acc", "S-L_FULL_adap",
                                                  "lin_FULL_s_rp"]
    assert all(len(line.split()) == 2 + 6 for line in lines)


def test_an_unknown_effect_is_refused_naming_the_valid_ones():
    done = _probe("--effect", "backlash")
    assert done.returncode != 0 and "unknown effect 'backlash'; valid: none, delay, ripple" in done.stderr
