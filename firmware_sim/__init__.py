"""The simulator layer: the quadrotor plant, the closed loop, scenario data and campaigns.
It depends on the quadmpc runtime and on nothing above it (no CLI, no plotting)."""
