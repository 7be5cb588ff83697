"""A tiny node for the pa10_ros tests: declares the schema demo_node.yaml, runs with run_node."""
from __future__ import annotations

import gc
import os
import sys
import time
from pathlib import Path

from rclpy.node import Node
from std_msgs.msg import String

from pa10_graph import ParameterSchema
from pa10_ros import declare_from_schema, run_node
from pa10_ros.dds import PROFILES_VARIABLE

SCHEMA = ParameterSchema.load(Path(__file__).with_name("demo_node.yaml"))


class DemoNode(Node):
    def __init__(self, **kwargs: object) -> None:
        super().__init__("demo_node", **kwargs)
        self.values = declare_from_schema(self, SCHEMA)
        if self.values["start_delay_s"]:
            self.get_logger().info("starting")
            time.sleep(self.values["start_delay_s"])
            self.create_publisher(String, "started", 1)  # as a node builds its entities after a slow step
        self.finished = False
        self.exit_code = 0
        self.ticks = 0
        self.frozen_at_first_tick: int | None = None  # objects out of the collector's reach then
        if self.values["ticks"]:
            self.create_timer(0.01, self._tick)
        self.get_logger().info(f"ready; profiles: {os.environ.get(PROFILES_VARIABLE)}")

    def _tick(self) -> None:
        if self.frozen_at_first_tick is None:
            self.frozen_at_first_tick = gc.get_freeze_count()
            self.get_logger().info(f"frozen at the first tick {self.frozen_at_first_tick}")
        self.ticks += 1
        if self.ticks >= self.values["ticks"]:
            self.finished, self.exit_code = True, self.values["exit_code"]

    def stop_summary(self) -> str:
        return f"ticks {self.ticks}"


def main(args: list[str] | None = None) -> int:
    return run_node(DemoNode, args)


if __name__ == "__main__":
    sys.exit(main())
