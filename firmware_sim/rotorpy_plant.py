"""An independent plant for `quadmpc.Controller`: a RotorPy multirotor (rotorpy==3.0.0).

RotorPy (https://github.com/spencerfolk/rotorpy) is a rigid-body quadrotor simulator with
first-order motors, rotor drag, induced inflow and translational lift, written by people who
never saw this project. It is driven here through its "cmd_ctbr" abstraction (collective
thrust + body rates), which is what our flight step outputs, or through rotor speeds, what
RotorPy's own SE3Control outputs (quadmpc_tools.flight_peers flies both on it).

Conventions (checked by tests/test_rotorpy.py):

* world frame z up (RotorPy's weight is (0, 0, -m g)); ``x``, ``v`` are world-frame;
* ``q`` is a unit quaternion, scalar LAST [i, j, k, w] (scipy order), and
  ``Rotation.from_quat(q).as_matrix()`` is body -> world; ``w`` is the body-frame rate;
* ``cmd_ctbr`` takes ``cmd_thrust`` in NEWTONS (our m/s^2 times the mass) and ``cmd_w`` in
  rad/s, body frame;
* its rate loop is P-only, moment = I k_w (w_cmd - w) (no integrator, no gyroscopic term),
  evaluated once per integration call and held over it. It is therefore as fast as our
  inner step: INNER_DT = 2 ms, a 500 Hz rate loop. Motors are first order (tau_m) and
  clipped to [rotor_speed_min, rotor_speed_max] rad/s;
* the accelerometer is RotorPy's v-dot at the sample instant, which is R f_spec + g_vec
  (0 at hover), exactly the controller's ``a``. It depends on the rotor speeds of the state
  only, not on the command.

RotorPy internals used, and why the version is pinned (pyproject.toml, ``test`` extras):
``Multirotor._s_dot_fn``, ``Multirotor._pack_state`` / ``_unpack_state`` (private) and
``get_cmd_motor_speeds`` drive the ``rk4`` integrator below; the two params dicts and the
meaning of ``k_w`` are read as 3.0.0 ships them. The ``rk4`` path repeats what
``Multirotor.step`` does per call (motor command from the control abstraction, clip, integrate
with the command held, renormalise q) with classical RK4 instead of scipy's adaptive
``solve_ivp``. The first-order motors are the stiffest term, so the RK4 step is at most
tau_m / 4: 2 steps per 2 ms for the Hummingbird's 5 ms motors, 1 for the Crazyflie's 72 ms.
The accuracy asked of it is RotorPy's own default integration's (RK45, rtol 1e-3: 2.1e-6 m
off the tight solution over a 2 s Hummingbird manoeuvre); tau_m / 4 gives 1.6e-6 m there,
one step per 2 ms 2.9e-5 m, so tau_m / 4 is the longest step that is as good as RotorPy's
default. That is ~4x (Hummingbird) and ~5x (Crazyflie) faster than ``Multirotor.step``;
tests/test_rotorpy.py checks it against ``Multirotor.step`` run at tight tolerances.
``integrator="rotorpy"`` uses ``Multirotor.step``
unchanged (``integrator_kwargs`` go to solve_ivp).
Only ``rotorpy.vehicles.{multirotor,hummingbird_params,crazyflie_params}`` are imported (and
``rotorpy.sensors.imu`` when ``imu_noise`` asks for RotorPy's IMU); they need numpy and scipy only (torch is an optional try/except import there).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
from rotorpy.vehicles.crazyflie_params import quad_params as _CRAZYFLIE
from rotorpy.vehicles.hummingbird_params import quad_params as _HUMMINGBIRD
from rotorpy.vehicles.multirotor import Multirotor
from scipy.spatial.transform import Rotation

from quadmpc import Vehicle

G = 9.81                 # RotorPy's gravity (Multirotor.g), also our Vehicle's default
INNER_DT = 0.002         # s, integration step = rate-loop period (500 Hz)
RK4_STEP_PER_TAU_M = 1.0 / 4.0   # rk4 step <= tau_m / 4 (the motors are the stiffest term)


def physical_f_max(params: dict) -> float:
    """Mass-normalised thrust with every rotor at rotor_speed_max, m/s^2."""
    return params["num_rotors"] * params["k_eta"] * params["rotor_speed_max"] ** 2 / params["mass"]


@dataclass(frozen=True)
class Airframe:
    params: dict              # RotorPy quad_params as shipped
    rate_tau: float | None    # default rate-loop time constant (k_w = 1/tau); None = shipped k_w
    vehicle: Vehicle          # the limits our controller is given for this airframe


AIRFRAMES = {
    # AscTec Hummingbird, 0.5 kg, motors tau_m 5 ms. Physically f_max = 100.3 m/s^2 (10.2 g)
    # and f_min = 0 (rotor_speed_min 0). The controller gets [5, 20] m/s^2: f_min 5 keeps the
    # rotors spinning (moment authority for the rate loop), f_max 2 g leaves 8 g of headroom
    # so the collective never starves the rate loop, and still hovers down to a thrust scale
    # of g / 20 = 0.49. omega_max 20 rad/s (RotorPy has no rate limit; the rate loop tracks
    # a 1 rad/s step with 63 % at 22 ms, no overshoot), v 3 m/s horizontal, 2 m/s vertical.
    # RotorPy ships k_w = 1 1/s (a 1 s rate loop, meant for its other abstractions), so the
    # rate loop is set from a time constant instead: k_w = 1/tau, tau = 20 ms by default.
    "hummingbird": Airframe(_HUMMINGBIRD, 0.020,
                            Vehicle(f_min=5.0, f_max=20.0, omega_max=20.0, g=G, v_max_xy=3.0,
                                    v_max_z=2.0)),
    # Crazyflie 2.0, 30 g, motors tau_m 72 ms. Physically f_max = 19.2 m/s^2 (1.95 g); the
    # controller gets f_max 1.6 g so ~0.35 g stays for differential thrust, f_min 4 m/s^2,
    # omega_max 10 rad/s, v 1.5 m/s horizontal and 1 m/s vertical (a small, slow airframe).
    # Its shipped k_w = 200 1/s is kept: with 72 ms motors that rate loop is lightly damped
    # (1 rad/s step: 63 % at 24 ms, 72 % overshoot at 60 ms), a deliberately harsh plant.
    "crazyflie": Airframe(_CRAZYFLIE, None,
                          Vehicle(f_min=4.0, f_max=1.6 * G, omega_max=10.0, g=G, v_max_xy=1.5,
                                  v_max_z=1.0)),
}


def vehicle_for(airframe: str) -> Vehicle:
    """The quadmpc.Vehicle (limits given to the controller) of a RotorPy airframe."""
    return AIRFRAMES[airframe].vehicle


class RotorPyPlant:
    """A RotorPy Multirotor driven by mass-normalised collective thrust (m/s^2) and body
    rates (rad/s), each command held for one control period.

    airframe      "hummingbird" or "crazyflie"
    p0, yaw0      initial position (m) and yaw (rad); level, at rest, rotors at hover speed
    rate_tau      rate-loop time constant, s (k_w = 1/tau); None = the airframe's default
    thrust_scale  the collective thrust the rotors deliver per commanded unit (battery sag,
                  a heavier payload: s < 1); an attribute, so a schedule may change it.
                  Applied to the collective command only: the rate loop (moments) is
                  RotorPy's own and keeps its authority, as a flight controller's would.
    mass_scale    the true mass over the mass the commands are converted with (a payload the
                  controller is not told about); the inertia is left as shipped
    wind          constant wind, world frame, m/s (RotorPy's drag acts on v - wind)
    noise         None, or (pos m, vel m/s, acc m/s^2) white-noise standard deviations of
                  the measurement; R is given exact. ``seed`` seeds it.
    imu_noise     None, or a multiple of RotorPy's accelerometer noise density: the
                  accelerometer is then RotorPy's own IMU model (rotorpy.sensors.imu.Imu,
                  500 Hz, no bias) sampled at every physics step, and ``measure`` gives the
                  mean of the samples since the last control step, as an autopilot's IMU
                  pipeline integrates them (docs/flight.md, "Interface"). It replaces the
                  ``noise`` acceleration term.
    aero          RotorPy's aerodynamics (rotor drag, inflow, translational lift, frame drag)
    abstraction   RotorPy's control abstraction: "cmd_ctbr" (collective thrust + body rates,
                  what ``step`` sends) or "cmd_motor_speeds" (what RotorPy's own SE3Control
                  outputs natively; sent with ``step_control``)
    integrator    "rk4" (default, see the module docstring) or "rotorpy" (Multirotor.step,
                  with ``integrator_kwargs`` for scipy's solve_ivp; None = RotorPy's RK45)
    """

    def __init__(self, airframe: str = "hummingbird", p0=(0.0, 0.0, 2.0), yaw0: float = 0.0,
                 rate_tau: float | None = None, thrust_scale: float = 1.0,
                 mass_scale: float = 1.0, wind=(0.0, 0.0, 0.0), noise=None,
                 seed: int = 0, aero: bool = True, integrator: str = "rk4",
                 integrator_kwargs: dict | None = None, abstraction: str = "cmd_ctbr",
                 imu_noise: float | None = None):
        if integrator not in ("rk4", "rotorpy"):
            raise ValueError(f"integrator must be 'rk4' or 'rotorpy', got {integrator!r}")
        spec = AIRFRAMES[airframe]
        params = copy.deepcopy(spec.params)
        tau = spec.rate_tau if rate_tau is None else rate_tau
        if tau is not None:
            params["k_w"] = 1.0 / tau
        # the rk4 path does not add RotorPy's motor noise (both airframes ship it as 0)
        assert params.get("motor_noise_std", 0.0) == 0.0
        # self.mass converts mass-normalised commands to newtons: the mass the controller
        # believes; params["mass"] is what RotorPy flies
        self.airframe, self.mass = airframe, params["mass"]
        params["mass"] *= float(mass_scale)
        self.params = params
        self.vehicle = spec.vehicle
        self.f_max_physical = physical_f_max(spec.params)
        self.thrust_scale = float(thrust_scale)
        hover = math.sqrt(params["mass"] * G / (params["num_rotors"] * params["k_eta"]))
        self.state = {"x": np.array(p0, float), "v": np.zeros(3),
                      "q": Rotation.from_euler("z", yaw0).as_quat(),
                      "w": np.zeros(3), "wind": np.array(wind, float),
                      "rotor_speeds": np.full(params["num_rotors"], hover)}
        self.multirotor = Multirotor(params, initial_state=copy.deepcopy(self.state),
                                     control_abstraction=abstraction, aero=aero,
                                     integrator_kwargs=integrator_kwargs)
        self.control = ({"cmd_thrust": params["mass"] * G, "cmd_w": np.zeros(3)}
                        if abstraction == "cmd_ctbr"
                        else {"cmd_motor_speeds": self.state["rotor_speeds"].copy()})
        self.integrator = integrator
        self.rk4_substeps = max(1, math.ceil(INNER_DT / (RK4_STEP_PER_TAU_M * params["tau_m"])
                                             - 1e-9))
        self.noise = None if noise is None else tuple(float(s) for s in noise)
        self.rng = np.random.default_rng(seed)
        self.imu, self.imu_samples = None, []
        if imu_noise is not None:
            self.imu = rotorpy_imu(float(imu_noise), seed)
        self.t = 0.0
        # integration steps taken, and those whose rotor-speed command RotorPy clipped
        self.physics_steps = self.clipped_steps = 0

    # ---- truth -----------------------------------------------------------------------------
    @property
    def p(self) -> np.ndarray:
        return self.state["x"]

    @property
    def v(self) -> np.ndarray:
        return self.state["v"]

    @property
    def R(self) -> np.ndarray:
        """body -> world."""
        return Rotation.from_quat(self.state["q"]).as_matrix()

    @property
    def yaw(self) -> float:
        R = self.R
        return math.atan2(R[1, 0], R[0, 0])

    def acceleration(self) -> np.ndarray:
        """World-frame acceleration as an accelerometer gives it, R f_spec + g_vec."""
        return self.multirotor.statedot(self.state, self.control, 0.0)["vdot"]

    def imu_acceleration(self) -> np.ndarray:
        """One sample of RotorPy's IMU, as a world-frame acceleration (R f_spec + g_vec)."""
        meas = self.imu.measurement(self.state, {"vdot": self.acceleration(),
                                                 "wdot": np.zeros(3)})
        return self.R @ meas["accel"] + self.imu.gravity_vector

    def measure(self):
        """(p, v, a, R) for Controller.step, with the measurement noise if any."""
        p, v, a = self.p.copy(), self.v.copy(), self.acceleration().copy()
        if self.noise is not None:
            n = self.rng.standard_normal(9)
            p += self.noise[0] * n[0:3]
            v += self.noise[1] * n[3:6]
            a += self.noise[2] * n[6:9]
        if self.imu is not None:
            a = (np.mean(self.imu_samples, axis=0) if self.imu_samples
                 else self.imu_acceleration())
            self.imu_samples = []
        return p, v, a, self.R

    # ---- dynamics ----------------------------------------------------------------------------
    def step(self, thrust: float, rates, duration: float) -> None:
        """Hold (thrust m/s^2, body rates rad/s) for ``duration`` s in INNER_DT steps."""
        self.step_control(self.ctbr(thrust, rates), duration)

    def ctbr(self, thrust: float, rates) -> dict:
        """RotorPy's cmd_ctbr control dict of (thrust m/s^2, body rates rad/s)."""
        return {"cmd_thrust": self.thrust_scale * float(thrust) * self.mass,
                "cmd_w": np.array(rates, float)}

    def step_control(self, control: dict, duration: float) -> None:
        """Hold a RotorPy control dict of the plant's abstraction for ``duration`` s."""
        self.control = control
        n = max(1, round(duration / INNER_DT))
        h = duration / n
        for _ in range(n):
            cmd = self.multirotor.get_cmd_motor_speeds(self.state, self.control)
            clipped = np.clip(cmd, self.multirotor.rotor_speed_min,
                              self.multirotor.rotor_speed_max)
            self.physics_steps += 1
            self.clipped_steps += bool(np.any(clipped != cmd))
            if self.integrator == "rk4":
                self._rk4(h, clipped)
            else:
                self.state = self.multirotor.step(self.state, self.control, h)
            if self.imu is not None:
                self.imu_samples.append(self.imu_acceleration())
        self.t += duration

    def _rk4(self, h: float, cmd: np.ndarray) -> None:
        """One integration step with the (clipped) rotor-speed command held."""
        mr = self.multirotor
        s = Multirotor._pack_state(self.state)
        h /= self.rk4_substeps
        for _ in range(self.rk4_substeps):    # the motor command is held, as in step()
            k1 = mr._s_dot_fn(0.0, s, cmd)
            k2 = mr._s_dot_fn(0.0, s + 0.5 * h * k1, cmd)
            k3 = mr._s_dot_fn(0.0, s + 0.5 * h * k2, cmd)
            k4 = mr._s_dot_fn(0.0, s + h * k3, cmd)
            s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        state = Multirotor._unpack_state(s)
        state["q"] = state["q"] / np.linalg.norm(state["q"])
        self.state = state


def rotorpy_imu(density_multiple: float, seed: int):
    """RotorPy's IMU with its default accelerometer noise density times ``density_multiple``,
    no bias or bias walk. It draws from numpy's global generator, which this seeds."""
    from rotorpy.sensors.imu import Imu

    np.random.seed(seed)
    return Imu(accelerometer_params={
        "initial_bias": np.zeros(3), "random_walk": np.zeros(3),
        "noise_density": density_multiple * (0.038 ** 2) * np.ones(3)})


def fly(controller, plant: RotorPyPlant, duration: float, target=None, thrust_scale_fn=None,
        on_step=None) -> dict:
    """Fly ``plant`` with ``controller`` for ``duration`` s at ``controller.dt``.

    ``target`` (3,): target mode (else the controller's path). ``thrust_scale_fn(t)`` sets
    plant.thrust_scale each step. Returns arrays: t, p, v, yaw (true), thrust, rates (the
    commands), cross_track (NaN in target mode), health (int bits), relaxed (status not
    SOLVED). Stops early, with what it has, if the vehicle leaves a 1 km box."""
    dt = float(controller.dt)
    keys = ("t", "p", "v", "yaw", "thrust", "rates", "cross_track", "health", "relaxed")
    log = {k: [] for k in keys}
    for k in range(round(duration / dt)):
        t = k * dt
        if thrust_scale_fn is not None:
            plant.thrust_scale = thrust_scale_fn(t)
        p, v, a, R = plant.measure()
        if target is None:
            cmd = controller.step(p, v, a, R)
        else:
            cmd = controller.step(p, v, a, R, target=target)
        log["t"].append(t)
        log["p"].append(plant.p.copy())
        log["v"].append(plant.v.copy())
        log["yaw"].append(plant.yaw)
        log["thrust"].append(cmd.thrust)
        log["rates"].append(np.array(cmd.body_rates, float))
        log["cross_track"].append(cmd.cross_track if target is None else math.nan)
        log["health"].append(int(cmd.health))
        log["relaxed"].append(cmd.status.name != "SOLVED")
        if on_step is not None:
            on_step(t, cmd, plant)
        plant.step(cmd.thrust, cmd.body_rates, dt)
        if not (np.all(np.isfinite(plant.p)) and np.max(np.abs(plant.p)) < 1e3):
            break
    return {k: np.array(v) for k, v in log.items()}
