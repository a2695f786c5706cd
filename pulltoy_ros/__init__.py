"""
Pulltoy control and Q-learning for a two-wheeled soccer robot, on ROS 2 Jazzy.

Layout: ``core`` is the ROS-free numpy core (simulation, control laws, Q-learning);
``nodes`` are thin rclpy wrappers around it; ``tools`` holds the ``pulltoy`` CLI,
bring-up, recording and analysis; ``testing`` is the harness for topic-level tests.
"""
