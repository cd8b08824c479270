"""The operator's terminal dashboard (textual). It observes the live loop; it is not wired into it."""
