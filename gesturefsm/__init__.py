"""gesturefsm: drive a robot arm with hand gestures.

Data flows one way: hand source -> features -> recognizers -> state machine -> robot.
"""

__version__ = "0.1.0"
