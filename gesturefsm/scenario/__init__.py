"""Headless scenario runs: a scene, a behaviour, an operator, and what must come out."""
