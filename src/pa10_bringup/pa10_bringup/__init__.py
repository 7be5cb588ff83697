"""Bring-up: the launcher, the recorder and bag player nodes, the parameter client, the graph
orchestrator of `pa10 experiment` and the `pa10` command (one thin module per verb in `verbs/`).

The top of the layers (docs/ARCHITECTURE.md): it may import every package below it; the modules
that import rclpy are its node modules (`*_node.py`).
"""
