"""`pa10 bag render`: a bag's joint states drawn on its platform motion (a duck-typed bag here:
the bag reader belongs to another package)."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pa10_analysis.bag_render import platform_poses_from_messages, poses_at, render_bag
from pa10_bringup.cli import build_parser

pytestmark = pytest.mark.parallel


def _motion(t: float, z: float):
    stamp = SimpleNamespace(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
    transform = SimpleNamespace(translation=SimpleNamespace(x=0.0, y=0.0, z=z),
                                rotation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp), points=[SimpleNamespace(transforms=[transform])])


class FakeBag:
    def __init__(self, n: int = 50, motion: bool = True):
        self.times = np.arange(n) * 0.02
        self.q = np.column_stack([0.3 * np.sin(self.times * (k + 1)) for k in range(6)])
        self.motion = [_motion(t, 0.1 * t) for t in self.times] if motion else []

    def has_topic(self, topic: str) -> bool:
        return topic != "/platform/motion" or bool(self.motion)

    def joint_states(self, topic: str) -> SimpleNamespace:
        assert topic == "/pa10/joint_states"
        return SimpleNamespace(stamp_s=self.times, position=self.q)

    def messages(self, topic: str) -> list:
        assert topic == "/platform/motion"
        return self.motion


def test_platform_poses_are_taken_at_the_joint_state_stamps() -> None:
    stamps, poses = platform_poses_from_messages([_motion(0.0, 0.0), _motion(0.5, 1.0), _motion(1.0, 2.0)])
    np.testing.assert_allclose(stamps, [0.0, 0.5, 1.0])
    at = poses_at(np.array([-0.1, 0.0, 0.49, 0.5, 2.0]), stamps, poses)
    np.testing.assert_allclose(at[:, 2], [0.0, 0.0, 0.0, 1.0, 2.0])
    assert poses_at(np.array([0.0, 1.0]), np.zeros(0), np.zeros((0, 7)))[:, 6].tolist() == [1.0, 1.0]


def test_render_bag_writes_a_strip_and_works_without_platform_motion(tmp_path: Path) -> None:
    out = render_bag("bags/fake", tmp_path / "run.png", frames=3, reader=lambda path: FakeBag())
    assert out.read_bytes()[:4] == b"\x89PNG"
    out = render_bag("bags/fake", tmp_path / "fixed.png", frames=2, reader=lambda path: FakeBag(motion=False))
    assert out.exists()


def test_the_bag_verb_has_the_render_command() -> None:
    args = build_parser("bag").parse_args(["bag", "render", "bags/run", "--out", "run.gif", "--fps", "5"])
    assert (args.bag, args.out, args.fps, args.frames) == ("bags/run", Path("run.gif"), 5.0, 8)
    assert args.func.__name__ == "run_render"
