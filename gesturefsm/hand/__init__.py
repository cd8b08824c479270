"""The hand side of the pipeline: frames, sources, recordings, features, buffers."""
