"""Simulated PA10-6CE on its moving base: the plant node."""
