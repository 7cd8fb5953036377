"""Build-time code generator: CasADi model of the per-axis jerk MPC -> C in generated/."""
