"""Thin rclpy nodes: parameters, topics, services and conversions around the core."""
