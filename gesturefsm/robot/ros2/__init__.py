"""The ROS 2 robot backend over Zenoh, and the simulator on the far side of it (the ``ros2`` extra)."""
