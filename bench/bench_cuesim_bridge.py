"""Per-call cost of the cuesim_bridge library next to its bare-Python/numpy floor.

What runs every 2 ms cycle of a lockstep run: one ``PlatformEmulator.motion`` (emulator node);
every 15th cycle one trajectory sample, one limiter call, one encode and one decode on each side.
Targets: all of it far below the 2 ms cycle; the codec within a few x of a bare struct call.
"""
import socket
import struct

import numpy as np
from common import per_call_us, write_table

from cuesim_bridge import (
    EnvelopeLimiter,
    PlatformEmulator,
    PlatformMotion,
    decode_command,
    encode_command,
    make_platform_trajectory,
)
from cuesim_bridge.kinematics import (
    angular_acceleration_in_world,
    angular_velocity_in_world,
    quaternion_from_rpy,
    rotation_from_rpy,
)
from pa10_dynamics import BaseMotion

POSE = np.array([0.01, -0.02, 0.03, 0.1, -0.2, 0.05])


def _bare_sines(trajectory):
    a, w, p = trajectory.amplitude, trajectory.omega_rad_s, trajectory.phase_rad
    return lambda: np.sin(w * 7.3 + p) @ a


def _emulator_cycle_cost():
    """us per motion() call in the node's pattern: a command every 15 ticks, motion every tick."""
    trajectory = make_platform_trajectory("sea_all_2", duration=1e6, seed=0)
    commands = [trajectory.sample(0.03 * n)[0] for n in range(200)]
    state = {"emulator": PlatformEmulator(), "k": 0}

    def tick():
        k = state["k"]
        if k % 15 == 0:
            n = k // 15
            if n >= len(commands):             # restart: keep the measured pattern stationary
                state["emulator"], state["k"], n, k = PlatformEmulator(), 0, 0, 0
            state["emulator"].command(0.03 * n, commands[n])
        state["emulator"].motion(0.002 * k)
        state["k"] = k + 1

    return tick


def main():
    rows = []
    for name in ("sin_r2p0", "sin2_s20", "sea_all_2"):
        trajectory = make_platform_trajectory(name, duration=1e6, seed=0)
        target = per_call_us(lambda trajectory=trajectory: trajectory.sample(7.3))
        floor = per_call_us(_bare_sines(trajectory))
        rows.append([f"trajectory {name}.sample(t) ({trajectory.amplitude.size} sinusoids)", f"{target:.2f}",
                     f"numpy sin + dot of the same sinusoids: {floor:.2f}", f"{target / floor:.1f}"])
    sea = make_platform_trajectory("sea_all_2", duration=1e6, seed=0)
    times = np.arange(0.0, 2.0, 0.002)
    target = per_call_us(lambda: sea.sample_many(times)) / times.size
    floor = per_call_us(lambda: np.sin(np.outer(times, sea.omega_rad_s) + sea.phase_rad) @ sea.amplitude) / times.size
    rows.append(["sea_all_2.sample_many, per sample (1000 at once)", f"{target:.3f}",
                 f"numpy outer sin @ amplitudes: {floor:.3f}", f"{target / floor:.1f}"])

    phi, state = np.eye(4), np.zeros((4, 6))
    floor = per_call_us(lambda: phi @ state)
    target = per_call_us(_emulator_cycle_cost())
    rows.append(["PlatformEmulator cycle: motion(t) (+ command every 15th)", f"{target:.2f}",
                 f"bare 4x4 @ 4x6 propagation: {floor:.2f}", f"{target / floor:.1f}"])
    target = per_call_us(lambda: PlatformMotion.from_pose(0, POSE, POSE, POSE))
    rows.append(["PlatformMotion.from_pose (checked; motion() uses the unchecked build)", f"{target:.2f}", "", ""])
    # What motion() pays for the world-frame form, next to the kinematics functions it fuses
    # (rotation, quaternion, angular velocity and acceleration, each with its own sines and arrays).
    rpy = POSE[3:].tolist()
    floor = per_call_us(lambda: (rotation_from_rpy(*rpy), quaternion_from_rpy(*rpy),
                                 angular_velocity_in_world(rpy, rpy), angular_acceleration_in_world(rpy, rpy, rpy)))
    target = per_call_us(lambda: PlatformMotion._build(0, POSE, POSE, POSE))
    rows.append(["PlatformMotion._build (unchecked, fused trigonometry)", f"{target:.2f}",
                 f"the four kinematics calls alone: {floor:.2f}", f"{target / floor:.1f}"])
    motion = PlatformMotion.from_pose(0, POSE, POSE, POSE)
    args = (motion.rotation_platform_in_world, motion.position_platform_in_world, motion.linear_velocity_in_world,
            motion.angular_velocity_in_world, motion.linear_acceleration_in_world,
            motion.angular_acceleration_in_world)
    floor = per_call_us(lambda: [np.array([1.0, 2.0, 3.0]) for _ in range(3)])
    target = per_call_us(lambda: BaseMotion.from_platform(*args, offset_x=0.1))
    rows.append(["BaseMotion.from_platform of an emulator motion (the lab's arm-base motion, checked)",
                 f"{target:.2f}", f"its three result arrays alone: {floor:.2f}", f"{target / floor:.1f}"])

    limiter = EnvelopeLimiter()
    limit = limiter.envelope.position_limit
    floor = per_call_us(lambda: np.clip(np.clip(POSE, -limit, limit) - POSE, -limit, limit))
    target = per_call_us(lambda: limiter.limit(POSE, 0.03))
    rows.append(["EnvelopeLimiter.limit", f"{target:.2f}", f"two np.clip: {floor:.2f}", f"{target / floor:.1f}"])

    fmt = struct.Struct("<4sBBHIq6d")
    values = POSE.tolist()
    floor = per_call_us(lambda: fmt.pack(b"CSIM", 1, 1, 0, 7, 30_000_000, *values))
    target = per_call_us(lambda: encode_command(7, 30_000_000, POSE))
    rows.append(["encode_command", f"{target:.2f}", f"bare struct.pack: {floor:.2f}", f"{target / floor:.1f}"])
    data = encode_command(7, 30_000_000, POSE)
    floor = per_call_us(lambda: fmt.unpack(data))
    target = per_call_us(lambda: decode_command(data))
    rows.append(["decode_command (validating)", f"{target:.2f}", f"bare struct.unpack: {floor:.2f}",
                 f"{target / floor:.1f}"])

    a, b = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    a.bind(("127.0.0.1", 0))
    b.bind(("127.0.0.1", 0))
    address = b.getsockname()

    def round_trip():
        a.sendto(data, address)
        b.recv(100)

    rows.append(["UDP loopback sendto + recv of one packet (context)", f"{per_call_us(round_trip):.2f}", "", ""])
    a.close()
    b.close()
    write_table("cuesim_bridge", "cuesim_bridge: per-call time (us)",
                ["call", "us per call", "baseline (us)", "ratio"], rows,
                "Budget: one 2 ms arm cycle = 2000 us. Baselines run in the same process, same inputs.")


if __name__ == "__main__":
    main()
