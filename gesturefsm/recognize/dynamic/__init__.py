"""Dynamic gestures: trajectories, DTW, ProMPs, learned models and the landmark network, their data, spotting in a stream."""
