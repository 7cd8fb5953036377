"""The two controllers behind one interface: ``control(t, plant, flat)`` -> a RotorPy
control dict of the pilot's ``abstraction``, called every ``period`` s and held in between.

Each flies the way it is built to: quadmpc through RotorPy's collective thrust + body-rate
interface (behind it, RotorPy's P rate loop); SE3Control through rotor speeds (its own
attitude loop), which is what RotorPy's simulator gives it by default. Both meet the same
rigid body, motors, rotor-speed limits and aerodynamics."""
from __future__ import annotations

import numpy as np

from firmware_sim.rotorpy_plant import INNER_DT
from quadmpc import Controller


class QuadmpcPilot:
    """quadmpc in target mode: the reference point with its velocity and acceleration as
    feed-forward, at the drop's control period. It reads an accelerometer: exact, or
    RotorPy's IMU model with its noise density scaled by ``accel_noise``, sampled at the
    IMU's 500 Hz and averaged over the control period as an autopilot's IMU pipeline does
    (the plant's ``imu_noise``; docs/flight.md, "Interface")."""

    name = "quadmpc"
    abstraction = "cmd_ctbr"

    def __init__(self, vehicle, task, seed: int = 0):
        self.controller = Controller(vehicle, None)
        self.period = float(self.controller.dt)
        self.yaw = task.yaw
        self.imu_noise = task.accel_noise if task.accel_noise > 0.0 else None

    def accelerometer(self, plant) -> np.ndarray:
        return plant.acceleration() if plant.imu is None else plant.measure()[2]

    def control(self, t, plant, flat) -> dict:
        cmd = self.controller.step(plant.p, plant.v, self.accelerometer(plant), plant.R,
                                   target=flat["x"], target_velocity=flat["x_dot"],
                                   target_acceleration=flat["x_ddot"], yaw=self.yaw)
        return plant.ctbr(cmd.thrust, cmd.body_rates)


class SE3Pilot:
    """RotorPy's SE3Control as RotorPy's simulator runs it: every physics step (500 Hz),
    from the true state, its rotor-speed command. It is given the nominal parameters: with a
    mass mismatch it does not know the true mass either."""

    name = "SE3"
    abstraction = "cmd_motor_speeds"

    def __init__(self, params: dict, task, seed: int = 0):
        from rotorpy.controllers.quadrotor_control import SE3Control

        self.controller = SE3Control(params)
        self.period = INNER_DT
        self.yaw = task.yaw

    def control(self, t, plant, flat) -> dict:
        if self.yaw is not None:
            flat = {**flat, "yaw": self.yaw, "yaw_dot": 0.0, "yaw_ddot": 0.0}
        out = self.controller.update(t, plant.state, flat)
        return {"cmd_motor_speeds": out["cmd_motor_speeds"]}
