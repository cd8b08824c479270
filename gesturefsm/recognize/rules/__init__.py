"""Deterministic recognition: gesture files, the rules recognizer, its dynamic detectors, threshold tuning."""
