"""The quick command line (issue 10 item 5): `pa10 --help` imports argparse-level modules only,
and each verb imports what it uses when it runs (tests never assert on time, only on imports)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from pa10_bringup.cli import VERBS, build_parser

pytestmark = pytest.mark.parallel

HEAVY = ("numpy", "scipy", "rclpy", "pinocchio", "matplotlib", "dask", "distributed", "rosbags", "mcap",
         "pa10_dynamics", "pa10_sim", "pa10_controllers")


def _imported_after(argv: list[str]) -> set[str]:
    code = ("import sys\nfrom pa10_bringup.cli import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(result.stderr.strip().splitlines()[-1].split()) if result.stderr.strip() else set()


def test_help_imports_nothing_heavy():
    assert _imported_after(["--help"]) == set()
    assert _imported_after(["bag", "--help"]) == set()


def test_analyze_imports_neither_pinocchio_nor_rclpy_nor_matplotlib_nor_scipy_signal(tmp_path):
    from pa10_metrics.synthetic import synthetic_run, write_synthetic_bag

    bag = tmp_path / "bag"
    write_synthetic_bag(bag, synthetic_run(1.0, seed=0), {"controller": "PD", "platform": "zero", "arm": "sine"})
    code = ("import sys\nfrom pa10_bringup.cli import main\n"
            f"status = main(['analyze', {str(bag)!r}])\n"
            "print(status, *(m for m in ('pinocchio', 'rclpy', 'matplotlib', 'scipy.signal', 'dask') "
            "if m in sys.modules), file=sys.stderr)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stderr.strip().splitlines()[-1] == "0"


def test_every_verb_module_registers_its_arguments():
    parser = build_parser()  # every verb's module imported and registered
    required = {"bag": ["bag", "info", "B"], "param": ["param", "list", "/n"], "analyze": ["analyze", "B"],
                "campaign": ["campaign", "--out", "d"], "report": ["report", "--out", "d"],
                "identify": ["identify", "check"], "fidelity": ["fidelity", "results.csv"],
                "calibrate": ["calibrate", "--out", "p.yaml"]}
    for verb, _, _ in VERBS:
        args = parser.parse_args(required.get(verb, [verb]))
        assert args.command == verb and callable(args.func)
