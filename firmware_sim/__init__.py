"""Simulated plant (quadrotor dynamics, wind, sensor noise) for closed-loop tests."""
