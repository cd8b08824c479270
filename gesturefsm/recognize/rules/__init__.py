"""Deterministic recognition: gesture files, their condition kinds, dynamic detectors and thresholds, the rules recognizer."""
