"""
rosbag2 (Jazzy) MCAP bags of the pulltoy graph: write, read, recover, analyze.

ROS-free except where a function says so (``trajectory`` serializes with rclpy); the
nodes that record and play bags are :mod:`pulltoy_ros.nodes.recorder_node` and
:mod:`pulltoy_ros.nodes.player_node`. See docs/bags.md for the format guarantees and the
episode/controller labelling convention.
"""

from pulltoy_ros.bag.errors import BagError, SchemaError
from pulltoy_ros.bag.reader import BagReader, Batch, TopicInfo
from pulltoy_ros.bag.recover import recover, Recovery
from pulltoy_ros.bag.writer import BagWriter, new_bag_path

__all__ = [
    'BagError', 'BagReader', 'BagWriter', 'Batch', 'Recovery', 'SchemaError', 'TopicInfo',
    'new_bag_path', 'recover',
]
