"""
The ROS-free core: one physics, the control laws, discretization and Q-learning.

Nothing under this package imports rclpy; nodes, tools and tests all call it.
"""
