"""Pure domain layer: message and state dataclasses, parameters, seeding. No rclpy."""
