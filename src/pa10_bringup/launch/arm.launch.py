"""`ros2 launch pa10_bringup arm.launch.py [name:=value ...]`: see pa10_bringup.lab_launch (the
arguments: `ros2 launch pa10_bringup arm.launch.py --show-args`). Built from the graph description
that `pa10 experiment` runs (pa10_bringup.graph)."""
from pa10_bringup.lab_launch import generate


def generate_launch_description():  # launch's entry point
    return generate("arm")
