"""An example gesturefsm plugin: an idle hand source, a CSV observer and an arm, each one entry
point of its pyproject.toml; gesturefsm itself is not touched."""
