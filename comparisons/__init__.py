"""Runs the linear model and the multibody model on one description, compares, reports; the CLI."""
