"""Recognizers: processed frames in, per-gesture values and gesture events out."""
