"""CueSim 6-DOF motion platform: disturbance trajectories, network bridge and emulator."""
