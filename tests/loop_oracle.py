"""The real closed loop near hover, linearised numerically (an oracle for the flight step).

One control period maps the state

    X = (p, v, attitude rotation vector, flight memory: p_pred, v_pred, a_ref, a_cmd, thrust,
         d_hat, yaw_rate_ref, yaw_rate_cmd, z_pred, backoff)             (31 numbers)

through the real C flight step (``Controller``, target mode, fixed target) and a vehicle that
gets the actuation the step really commands: thrust magnitude and body rates held over the
period (firmware_sim's rigid body, RK4 with 200 substeps, an ideal rate loop), and an
accelerometer that reads R e3 f + g_vec. The memory's yaw reference is a setpoint (every
value is an equilibrium) and is held, and so is the yaw goal that hold mode keeps; the yaw
limits' state (the goal's slewed rate and the last w3) and the tracking-failure state (the predicted thrust axis, the jerk-box back-off) are
carried, so their dynamics are in the loop too. At hover the limits and the tracking check
are inactive and the back-off sits at its ceiling 1, where it is flat (clamped both sides):
the linearisation checks the loop they leave, not their saturated branches. Central
differences (backward for the back-off) give the 31 x 31 Jacobian.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from quadmpc import Controller, Vehicle
from firmware_sim.quadrotor import Quadrotor, QuadrotorParams

TARGET = np.array([0.0, 0.0, 2.0])
SIZE = 31                          # the loop state X above
BACKOFF = 30                       # its jerk-box back-off coordinate


class LinearisedLoop:
    def __init__(self, controller: Controller, target=TARGET) -> None:
        self.ctrl = controller
        self.target = np.asarray(target, float)
        self.g = controller.vehicle.g
        self.dt = controller.dt

    def equilibrium(self) -> np.ndarray:
        x = np.zeros(SIZE)
        x[0:3] = self.target
        x[9:12] = self.target          # p_pred
        x[21] = self.g                 # thrust
        x[29] = 1.0                    # z_pred: the thrust axis predicted at hover, e3
        x[BACKOFF] = 1.0               # backoff: the full jerk box
        return x

    def _vehicle(self, p, v, R, thrust, rates):
        par = QuadrotorParams(f_min=1e-3, f_max=1e3, omega_max=1e3, g=self.g,
                              sim_dt=self.dt / 200)
        q = Quadrotor(par, p0=p, v0=v)
        q.R, q.thrust = R.copy(), thrust
        q.step(thrust, rates, self.dt)
        return q.p, q.v, q.R

    def step(self, x: np.ndarray) -> np.ndarray:
        p, v = x[0:3], x[3:6]
        R = Rotation.from_rotvec(x[6:9]).as_matrix()
        thrust = x[21]
        self.ctrl.load_memory({"initialized": True, "p_pred": x[9:12], "v_pred": x[12:15],
                               "a_ref": x[15:18], "a_cmd": x[18:21], "thrust": thrust,
                               "d_hat": x[22:25], "yaw_ref": 0.0, "yaw_rate_ref": x[25],
                               "yaw_goal": 0.0, "yaw_rate_cmd": x[26], "z_pred": x[27:30],
                               "backoff": x[BACKOFF]})
        a = R[:, 2] * thrust - np.array([0.0, 0.0, self.g])
        cmd = self.ctrl.step(p, v, a, R, target=self.target)
        p1, v1, R1 = self._vehicle(p, v, R, cmd.thrust, cmd.body_rates)
        m = self.ctrl.memory
        return np.concatenate([p1, v1, Rotation.from_matrix(R1).as_rotvec(), m["p_pred"],
                               m["v_pred"], m["a_ref"], m["a_cmd"], [m["thrust"]], m["d_hat"],
                               [m["yaw_rate_ref"], m["yaw_rate_cmd"]],
                               m["z_pred"], [m["backoff"]]])

    def jacobian(self, eps: float) -> tuple[np.ndarray, float]:
        """(J, |F(x0) - x0|): the Jacobian at hover and how far hover is from a fixed point."""
        x0 = self.equilibrium()
        J = np.zeros((SIZE, SIZE))
        for i in range(SIZE):
            dx = np.zeros(SIZE)
            dx[i] = eps
            if i == BACKOFF:       # 1 is its ceiling (the step refuses more): backward
                J[:, i] = (self.step(x0) - self.step(x0 - dx)) / eps
            else:
                J[:, i] = (self.step(x0 + dx) - self.step(x0 - dx)) / (2 * eps)
        return J, float(np.max(np.abs(self.step(x0) - x0)))


def spectral_radius(J: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def loop_radius(instance, precision: str, vehicle: Vehicle | None = None) -> tuple[float, float]:
    """(spectral radius of the real loop, |F(x0) - x0|) at the instance's defaults."""
    ctrl = Controller(vehicle or Vehicle(f_min=5.0, f_max=20.0, omega_max=20.0, v_max_xy=3.0,
                                         v_max_z=2.0),
                      None, precision=precision, instance=instance)
    eps = 1e-5 if precision == "float64" else 1e-3
    J, fixed = LinearisedLoop(ctrl).jacobian(eps)
    return spectral_radius(J), fixed
