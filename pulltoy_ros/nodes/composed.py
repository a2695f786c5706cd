"""
All three nodes of the graph in one process on one executor (rclpy's composition).

``python -m pulltoy_ros.nodes.composed --ros-args --params-file config/pulltoy.yaml``;
per-node settings come from the file's node sections (a ``-p`` would reach every node).
"""

from __future__ import annotations

import sys

from pulltoy_ros.nodes.base import run
from pulltoy_ros.nodes.learner_node import LearnerNode
from pulltoy_ros.nodes.pulltoy_node import PulltoyNode
from pulltoy_ros.nodes.sim_node import SimNode

GRAPH_NODES = (SimNode, PulltoyNode, LearnerNode)


def main(args: list[str] | None = None) -> None:
    """Run sim_node, pulltoy_node and learner_node composed until Ctrl-C or SIGTERM."""
    code = run(GRAPH_NODES, args)
    if code:
        sys.exit(code)


if __name__ == '__main__':
    main()
