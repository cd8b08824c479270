"""Learned static recognizers: pose features, GP and Bayesian-network models, their data, their live pose namer."""
