"""Shared rclpy glue for the HPA nodes: parameters from the core schema, message conversion, diagnostics, lifecycle."""
