"""ONBOARD: what the LM guidance computer computes. Sees navigated state and sensor data only.

Nothing in this package imports :mod:`apollo_descent.world` (a test enforces it).
"""
