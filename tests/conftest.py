"""Suite-wide settings.

Tests that start DDS participants isolate themselves: one ROS_DOMAIN_ID per test run (derived
from the process id, so two runs on one machine do not hear each other) and discovery restricted
to this host. Set here, at import time, before any test module imports rclpy.
"""
import os

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
