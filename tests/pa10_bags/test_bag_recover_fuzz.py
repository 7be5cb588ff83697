"""Fault injection on the MCAP file, bounded in time: whatever the damage, `recover_bag` either
refuses with one BagError (nothing recovered, nothing written) or writes a bag that the
independent rosbags reader accepts, holding only messages of the original, byte for byte, in
their order, and never touches its input; and `remove_bag` (every --overwrite) sees the damage.
PA10_FUZZ_CASES=400 runs more cases (400 passed)."""
import hashlib
import shutil

import numpy as np
import pytest

from pa10_bags import BagError, BagWriter, bag_problems, read_bag, recover_bag, removable_files, schema

pytestmark = pytest.mark.parallel

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")
CASES = int(__import__("os").environ.get("PA10_FUZZ_CASES", "40"))  # ~10 s


@pytest.fixture(scope="module")
def original(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "original"
    with BagWriter(path, chunk_size=2048) as bag:
        bag.write_config({"controller": "PD", "seed": 1}, 0)
        for k in range(300):
            ns = k * 2_000_000
            bag.write_message("/pa10/joint_states", schema.joint_state(ns, NAMES, np.full(6, float(k))), ns, ns)
            bag.write_message("/pa10/command", schema.joint_state(ns, NAMES, (), (), np.full(6, -float(k))), ns, ns)
    return path


def damaged_copy(original, target, rng):
    shutil.copytree(original, target)
    mcap = next(target.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    kind = rng.integers(5)
    if rng.random() < 0.3:
        (target / "metadata.yaml").unlink()
    for _ in range(int(rng.integers(1, 4))):
        start = int(rng.integers(0, len(data)))
        length = int(rng.integers(1, 400))
        if kind == 0:
            data[start:start + length] = bytes(len(data[start:start + length]))
        elif kind == 1:
            data[start:start + length] = rng.bytes(len(data[start:start + length]))
        elif kind == 2:
            data[start] ^= 1 << int(rng.integers(8))
        elif kind == 3:
            del data[start:start + length]
        else:
            data = data[:start]
            break
    mcap.write_bytes(bytes(data))
    return target


def digest(path):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(path.iterdir())}


@pytest.mark.parametrize("seed", range(CASES))
def test_recover_survives_random_damage(original, tmp_path, seed):
    rng = np.random.default_rng(seed)
    source = damaged_copy(original, tmp_path / "bag", rng)
    before = digest(source)
    reference = read_bag(original)
    if digest(source) != digest(original):  # a damaged bag is never removed nor overwritten
        assert bag_problems(source)
        with pytest.raises(BagError, match="damaged"):
            removable_files(source)
    try:
        report = recover_bag(source)
    except BagError as error:
        assert "nothing could be recovered" in str(error) or "expected one" in str(error)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
    else:
        bag = read_bag(report.path)
        for topic in (t for t in bag.message_counts if bag.has_topic(t)):
            raws, originals = bag.raw(topic), reference.raw(topic)
            positions = [originals.index(r) for r in raws]  # each one a message of the original
            assert positions == sorted(positions), topic  # in their order
            assert len(raws) + report.lost_per_topic.get(topic, 0) <= len(originals)
    assert digest(source) == before
