"""Simulated quadrotor plant for closed-loop tests ("MPC for MAV systems", eqs. 1-2).

State: position p and velocity v (world frame, z up), rotation R (body -> world)
and the achieved body rates omega (a first-order-lag state when rate_lag_tau > 0).
Inputs: mass-normalised collective thrust f (m/s^2) and body rates (rad/s).

    p' = v
    v' = R e3 f + g_vec + a_dist,   g_vec = (0, 0, -g),  a_dist = k_drag (w(t) - v)
    R' = R [omega]x
    omega' = (omega_cmd - omega) / tau          (omega = omega_cmd when tau == 0)
    |omega_i'| <= alpha_i h(f)                   (rotor-speed-like saturation, optional)

The last line is what a real rate loop meets at the edge: the rotors' speed range bounds the
differential thrust (roll/pitch moment) and the drag torque (yaw), and the collective uses up
that range as it nears either thrust limit. alpha = (rate_accel_max, rate_accel_max,
yaw_accel_max) is the angular acceleration available at mid-range collective and
h(f) = min(f - f_min, f_max - f) / ((f_max - f_min) / 2) in [0, 1] the headroom the
collective leaves: a controller that asks for full thrust gets no attitude authority, as on
rotors that are all at their maximum speed (RotorPy's clipped rotor commands).

Commands are held for the duration of a `Quadrotor.step` call and integrated with
classical RK4 on fixed substeps no longer than `QuadrotorParams.sim_dt`.  The
inner loop is plain Python float arithmetic: numpy on 3-vectors costs more per
call than the whole substep.  See docs/simulator.md for the design notes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from quadmpc.arguments import ArgumentError, integer, real, vector

__all__ = [
    "DEFAULT_WIND_DRAG_COEFF",
    "MAX_SIM_DT",
    "Quadrotor",
    "QuadrotorParams",
    "SensorNoise",
    "Wind",
    "WindProcess",
]

#: Largest allowed integration substep (s).
MAX_SIM_DT = 0.002

#: Drag coefficient (1/s) used when a `Wind` is given but `QuadrotorParams.drag_coeff`
#: is 0: without drag the wind could not act on the vehicle at all.
DEFAULT_WIND_DRAG_COEFF = 0.1

# Distinct SeedSequence stream ids, so Wind(seed=0) and SensorNoise(seed=0) do
# not draw the same normals.
_WIND_STREAM = 0x57494E44  # "WIND"
_NOISE_STREAM = 0x4E4F4953  # "NOIS"
_NORMAL_BLOCK = 3 * 4096


def _real(owner: str, name: str, value) -> float:
    """A finite real by the runtime's argument rules (no bool, text, complex, huge int)."""
    return real(name, value, label=f"{owner}.{name}")


def _seed(owner: str, value) -> int:
    return integer("seed", value, low=0, label=f"{owner}.seed", what="a non-negative int")


def _vec3(name: str, value) -> tuple[float, float, float]:
    arr = vector(name.split(".")[-1], value, (3,), label=name)
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class QuadrotorParams:
    """Plant parameters.  All fields must be finite; violations raise ArgumentError
    naming the field.

    Body-rate saturation: the roll/pitch pair is limited as a vector,
    ||(w1, w2)|| <= omega_max (direction preserved), and yaw separately,
    |w3| <= omega_max.
    """

    f_min: float = 2.0  # m/s^2, mass-normalised thrust limits (actuator saturation)
    f_max: float = 20.0
    omega_max: float = 6.0  # rad/s
    g: float = 9.81  # m/s^2
    rate_lag_tau: float = 0.0  # s, first-order lag of achieved rates; 0 = ideal
    thrust_scale: float = 1.0  # achieved thrust = thrust_scale * saturated command
    drag_coeff: float = 0.0  # 1/s, a_dist = drag_coeff * (wind - v)
    sim_dt: float = 0.002  # s, fixed integration step, 0 < sim_dt <= MAX_SIM_DT
    # rad/s^2 at mid-range collective (module docstring); inf = unbounded. Finite values
    # need rate_lag_tau > 0: the bound acts on the rate loop's response.
    rate_accel_max: float = math.inf
    yaw_accel_max: float = math.inf

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("rate_accel_max", "yaw_accel_max") and value == math.inf:
                continue
            object.__setattr__(self, f.name, _real("QuadrotorParams", f.name, value))
        checks = (
            ("f_min", self.f_min > 0, "> 0", f"must be > 0, got {self.f_min}"),
            ("f_max", self.f_max > self.f_min, "> f_min",
             f"({self.f_max}) must be > f_min ({self.f_min})"),
            ("omega_max", self.omega_max > 0, "> 0", f"must be > 0, got {self.omega_max}"),
            ("g", self.g > 0, "> 0", f"must be > 0, got {self.g}"),
            ("rate_lag_tau", self.rate_lag_tau >= 0, ">= 0",
             f"must be >= 0, got {self.rate_lag_tau}"),
            ("thrust_scale", self.thrust_scale > 0, "> 0",
             f"must be > 0, got {self.thrust_scale}"),
            ("drag_coeff", self.drag_coeff >= 0, ">= 0", f"must be >= 0, got {self.drag_coeff}"),
            ("sim_dt", 0 < self.sim_dt <= MAX_SIM_DT, f"in (0, {MAX_SIM_DT}]",
             f"must be in (0, {MAX_SIM_DT}], got {self.sim_dt}"),
            # RK4 on omega' = (wc - omega)/tau is unstable for sim_dt/tau > 2.78 (seen: NaN
            # within one control step at tau < 0.72 ms); a lag that short is no lag at all.
            ("rate_lag_tau", not 0 < self.rate_lag_tau < self.sim_dt, "0 or >= sim_dt",
             f"must be 0 or >= sim_dt ({self.sim_dt} s), got {self.rate_lag_tau}"),
            ("rate_accel_max", self.rate_accel_max > 0, "> 0 (inf: unbounded)",
             f"must be > 0, got {self.rate_accel_max}"),
            ("yaw_accel_max", self.yaw_accel_max > 0, "> 0 (inf: unbounded)",
             f"must be > 0, got {self.yaw_accel_max}"),
            ("rate_lag_tau", self.rate_lag_tau > 0 or (self.rate_accel_max == math.inf
                                                       and self.yaw_accel_max == math.inf),
             "> 0 with a finite rate_accel_max / yaw_accel_max",
             "must be > 0 when rate_accel_max or yaw_accel_max is finite (the bound acts on "
             "the rate loop's response)"))
        for name, ok, rule, text in checks:
            if not ok:
                raise ArgumentError(name, rule, f"QuadrotorParams.{name} {text}")


@dataclass(frozen=True)
class Wind:
    """Wind = mean + gust, the gust an independent Ornstein-Uhlenbeck (first-order
    Gauss-Markov) process per world axis with stationary std `gust_std` (per axis)
    and correlation time `gust_tau`.  The gust starts from a draw of its stationary
    distribution, so the process is stationary from t = 0.  Fully determined by
    `seed` and the substep sequence.
    """

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m/s, world frame
    gust_std: float = 0.0  # m/s, stationary std of each axis' gust
    gust_tau: float = 2.0  # s, correlation time
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", _vec3("Wind.mean", self.mean))
        for name in ("gust_std", "gust_tau"):
            object.__setattr__(self, name, _real("Wind", name, getattr(self, name)))
        if self.gust_std < 0:
            raise ArgumentError("gust_std", ">= 0", f"Wind.gust_std must be >= 0, got {self.gust_std}")
        if self.gust_tau <= 0:
            raise ArgumentError("gust_tau", "> 0", f"Wind.gust_tau must be > 0, got {self.gust_tau}")
        object.__setattr__(self, "seed", _seed("Wind", self.seed))

    def process(self) -> "WindProcess":
        """A fresh wind process at t = 0 (same seed -> same realisation)."""
        return WindProcess(self)

    def sample(self, n_steps: int, dt: float) -> np.ndarray:
        """Wind velocity at t = 0, dt, ..., (n_steps - 1) dt as an (n_steps, 3) array.

        Identical to what a `Quadrotor` with this wind sees at its substep starts
        when its substep length is `dt`.
        """
        proc = self.process()
        out = np.empty((int(n_steps), 3))
        for k in range(int(n_steps)):
            out[k] = proc.velocity
            proc.advance(dt)
        return out


class WindProcess:
    """Mutable state of one wind realisation.  `velocity` is the wind at the
    current time; `advance(h)` moves it h seconds on with the exact OU transition
    w <- mean + phi (w - mean) + gust_std sqrt(1 - phi^2) n,  phi = exp(-h / gust_tau),
    which keeps the stationary std at `gust_std` for any h.
    """

    def __init__(self, wind: Wind) -> None:
        self.wind = wind
        self._rng = np.random.default_rng([wind.seed, _WIND_STREAM])
        self._buf: list[float] = []
        self._i = 0
        n0, n1, n2 = self._normals3()
        s = wind.gust_std
        self._g = [s * n0, s * n1, s * n2]  # gust (deviation from the mean)
        self._h = math.nan
        self._phi = self._sig = 0.0

    def _normals3(self) -> tuple[float, float, float]:
        i = self._i
        if i + 3 > len(self._buf):
            # fixed-size blocks: the consumed sequence is independent of how the
            # caller chunks its steps
            self._buf = self._rng.standard_normal(_NORMAL_BLOCK).tolist()
            i = 0
        self._i = i + 3
        b = self._buf
        return b[i], b[i + 1], b[i + 2]

    @property
    def velocity(self) -> tuple[float, float, float]:
        m, g = self.wind.mean, self._g
        return (m[0] + g[0], m[1] + g[1], m[2] + g[2])

    def advance(self, h: float) -> None:
        if h != self._h:
            self._h = h
            self._phi = math.exp(-h / self.wind.gust_tau)
            self._sig = self.wind.gust_std * math.sqrt(max(0.0, 1.0 - self._phi * self._phi))
        n0, n1, n2 = self._normals3()
        phi, sig, g = self._phi, self._sig, self._g
        g[0] = phi * g[0] + sig * n0
        g[1] = phi * g[1] + sig * n1
        g[2] = phi * g[2] + sig * n2


@dataclass(frozen=True)
class SensorNoise:
    """Additive white Gaussian noise on the measured (p, v, a), per axis, seeded."""

    pos_std: float = 0.0  # m
    vel_std: float = 0.0  # m/s
    acc_std: float = 0.0  # m/s^2
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("pos_std", "vel_std", "acc_std"):
            value = _real("SensorNoise", name, getattr(self, name))
            if value < 0:
                raise ArgumentError(name, ">= 0", f"SensorNoise.{name} must be >= 0, got {value}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "seed", _seed("SensorNoise", self.seed))


def _attitude_from_thrust_dir(z: np.ndarray) -> np.ndarray:
    """Rotation with body z along unit vector `z` and zero yaw (ZYX convention:
    body x stays in the world x-z plane, x_b = e2 x z_b / |e2 x z_b|)."""
    x = np.cross((0.0, 1.0, 0.0), z)
    nx = np.linalg.norm(x)
    if nx < 1e-9:  # thrust along +-y: yaw is undefined, keep body x = world x
        x = np.array([1.0, 0.0, 0.0])
    else:
        x = x / nx
    y = np.cross(z, x)
    return np.column_stack((x, y, z))


class Quadrotor:
    """Simulated quadrotor.  Public state (numpy arrays, replaced by each `step`):

    t       time, s
    p, v    position, velocity (3,), world frame
    R       rotation body -> world (3, 3)
    omega   achieved body rates (3,), rad/s
    thrust  achieved mass-normalised thrust, m/s^2
    wind_velocity   wind at time t (3,), m/s (zeros without wind)
    saturation_counts  {"thrust": n, "rates": n}: step() calls whose command was clipped
    drag_coeff      drag coefficient in use (params.drag_coeff, or
                    DEFAULT_WIND_DRAG_COEFF if a wind is given and that is 0)
    """

    def __init__(
        self,
        params: QuadrotorParams,
        p0=(0.0, 0.0, 0.0),
        v0=(0.0, 0.0, 0.0),
        a0=(0.0, 0.0, 0.0),
        wind: Wind | None = None,
        noise: SensorNoise | None = None,
    ) -> None:
        if not isinstance(params, QuadrotorParams):
            raise TypeError(f"params must be a QuadrotorParams, got {type(params).__name__}")
        if wind is not None and not isinstance(wind, Wind):
            raise TypeError(f"wind must be a Wind or None, got {type(wind).__name__}")
        if noise is not None and not isinstance(noise, SensorNoise):
            raise TypeError(f"noise must be a SensorNoise or None, got {type(noise).__name__}")
        self.params = params
        self.wind = wind
        self.noise = noise
        self.t = 0.0
        self.p = np.array(_vec3("p0", p0))
        self.v = np.array(_vec3("v0", v0))
        a0v = np.array(_vec3("a0", a0))
        # R e3 f = a0 - g_vec: thrust along the desired specific force, yaw 0
        spec = a0v + np.array([0.0, 0.0, params.g])
        f0 = float(np.linalg.norm(spec))
        lo, hi = params.thrust_scale * params.f_min, params.thrust_scale * params.f_max
        if not lo <= f0 <= hi:
            raise ArgumentError(
                "a0", "a thrust the plant can produce",
                f"a0 needs thrust {f0:.6g} m/s^2, outside the achievable [{lo:.6g}, {hi:.6g}]")
        self.R = _attitude_from_thrust_dir(spec / f0)
        self.thrust = f0
        self.omega = np.zeros(3)
        self.saturation_counts = {"thrust": 0, "rates": 0}

        if wind is not None:
            self._wind_proc: WindProcess | None = wind.process()
            self.drag_coeff = params.drag_coeff if params.drag_coeff > 0 else DEFAULT_WIND_DRAG_COEFF
            self.wind_velocity = np.array(self._wind_proc.velocity)
        else:
            self._wind_proc = None
            self.drag_coeff = params.drag_coeff
            self.wind_velocity = np.zeros(3)
        self._noise_rng = (
            np.random.default_rng([noise.seed, _NOISE_STREAM]) if noise is not None else None
        )

    # ------------------------------------------------------------------ outputs
    def acceleration(self) -> np.ndarray:
        """True acceleration now: R e3 f_achieved + g_vec + drag (wind - v)."""
        a = self.R[:, 2] * self.thrust + self.drag_coeff * (self.wind_velocity - self.v)
        a[2] -= self.params.g
        return a

    def measured_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a) as the controller sees them: true values plus seeded white
        Gaussian noise (one fresh draw of 9 normals per call when noise is set)."""
        p, v, a = self.p.copy(), self.v.copy(), self.acceleration()
        if self._noise_rng is not None:
            n = self._noise_rng.standard_normal(9)
            p += self.noise.pos_std * n[0:3]
            v += self.noise.vel_std * n[3:6]
            a += self.noise.acc_std * n[6:9]
        return p, v, a

    # ----------------------------------------------------------------- dynamics
    def saturate(self, thrust_cmd: float, rates_cmd) -> tuple[float, tuple[float, float, float], bool, bool]:
        """Apply actuator limits; returns (thrust, rates, thrust_clipped, rates_clipped)."""
        par = self.params
        f = _real("step", "thrust_cmd", thrust_cmd)
        w1, w2, w3 = _vec3("rates_cmd", rates_cmd)
        f_sat = min(max(f, par.f_min), par.f_max)
        wm = par.omega_max
        rates_clipped = False
        nxy = math.hypot(w1, w2)
        if nxy > wm:
            s = wm / nxy
            w1, w2 = w1 * s, w2 * s
            rates_clipped = True
        if abs(w3) > wm:
            w3 = math.copysign(wm, w3)
            rates_clipped = True
        return f_sat, (w1, w2, w3), f_sat != f, rates_clipped

    def step(self, thrust_cmd: float, rates_cmd, duration: float) -> None:
        """Hold (thrust_cmd, rates_cmd) for `duration` seconds.

        The interval is split into n = ceil(duration / sim_dt) equal substeps
        (h = duration / n <= sim_dt; tolerance 1e-9 so 0.08 / 0.002 gives 40),
        each one RK4 step on (p, v, R, omega) followed by re-orthonormalisation
        of R.  The wind is sampled at each substep start and held over it.
        """
        par = self.params
        duration = _real("step", "duration", duration)
        if duration <= 0:
            raise ArgumentError("duration", "> 0", f"step duration must be > 0, got {duration}")
        f_sat, wc, t_clip, r_clip = self.saturate(thrust_cmd, rates_cmd)
        if t_clip:
            self.saturation_counts["thrust"] += 1
        if r_clip:
            self.saturation_counts["rates"] += 1

        n = max(1, math.ceil(duration / par.sim_dt - 1e-9))
        h = duration / n
        fs = par.thrust_scale * f_sat
        tau = par.rate_lag_tau
        if tau > 0:
            om = self.omega.tolist()
            ktau = 1.0 / tau
        else:
            om = list(wc)
            ktau = 0.0
        state = self.p.tolist() + self.v.tolist() + self.R.ravel().tolist() + om

        if self._wind_proc is not None:
            proc = self._wind_proc
            winds = []
            for _ in range(n):
                winds.append(proc.velocity)
                proc.advance(h)
            wind_end = proc.velocity
        else:
            winds = None
            wind_end = (0.0, 0.0, 0.0)

        head = min(f_sat - par.f_min, par.f_max - f_sat) / (0.5 * (par.f_max - par.f_min))
        alpha = (par.rate_accel_max * head, par.rate_accel_max * head, par.yaw_accel_max * head)
        state = _integrate(state, n, h, fs, par.g, self.drag_coeff, winds, wc, ktau,
                           None if alpha[0] == math.inf and alpha[2] == math.inf else alpha)

        self.p = np.array(state[0:3])
        self.v = np.array(state[3:6])
        self.R = np.array(state[6:15]).reshape(3, 3)
        self.omega = np.array(state[15:18])
        self.thrust = fs
        self.wind_velocity = np.array(wind_end)
        self.t += duration


def _clip(x, m):
    return m if x > m else (-m if x < -m else x)


def _integrate(state, n, h, fs, g, kd, winds, wc, ktau, alpha=None):
    """n RK4 substeps of length h on the 18 floats (p, v, R row-major, omega).

    Derivatives: p' = v; v' = fs R[:, 2] + (0, 0, -g) + kd (wind - v);
    R' = R [omega]x, i.e. row_i' = row_i x omega; omega' = ktau (wc - omega), each component
    clipped to +-alpha_i when alpha is given.
    After each substep R is pulled back onto SO(3) with one Newton step of the
    polar decomposition, R <- (3 I - R R^T) R / 2.
    """
    px, py, pz, vx, vy, vz, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2 = state
    c0, c1, c2 = wc
    h2 = 0.5 * h
    h6 = h / 6.0
    # constant part of v' (updated per substep when there is wind)
    u0, u1, u2 = 0.0, 0.0, -g

    def der(vx, vy, vz, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2):
        return (
            fs * r02 + u0 - kd * vx,
            fs * r12 + u1 - kd * vy,
            fs * r22 + u2 - kd * vz,
            r01 * o2 - r02 * o1, r02 * o0 - r00 * o2, r00 * o1 - r01 * o0,
            r11 * o2 - r12 * o1, r12 * o0 - r10 * o2, r10 * o1 - r11 * o0,
            r21 * o2 - r22 * o1, r22 * o0 - r20 * o2, r20 * o1 - r21 * o0,
            (c0 - o0) * ktau, (c1 - o1) * ktau, (c2 - o2) * ktau,
        )

    if alpha is not None:
        a0, a1, a2 = alpha
        unbounded = der

        def der(*x):
            d = unbounded(*x)
            return d[:12] + (_clip(d[12], a0), _clip(d[13], a1), _clip(d[14], a2))

    for k in range(n):
        if winds is not None:
            wx, wy, wz = winds[k]
            u0, u1, u2 = kd * wx, kd * wy, kd * wz - g
        x = (vx, vy, vz, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2)
        k1 = der(*x)
        s2 = [xi + h2 * ki for xi, ki in zip(x, k1)]
        k2 = der(*s2)
        s3 = [xi + h2 * ki for xi, ki in zip(x, k2)]
        k3 = der(*s3)
        s4 = [xi + h * ki for xi, ki in zip(x, k3)]
        k4 = der(*s4)
        # p' = v, so the p stage slopes are the stage velocities
        px += h6 * (vx + 2.0 * (s2[0] + s3[0]) + s4[0])
        py += h6 * (vy + 2.0 * (s2[1] + s3[1]) + s4[1])
        pz += h6 * (vz + 2.0 * (s2[2] + s3[2]) + s4[2])
        vx, vy, vz, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2 = [
            xi + h6 * (q1 + 2.0 * (q2 + q3) + q4) for xi, q1, q2, q3, q4 in zip(x, k1, k2, k3, k4)
        ]
        # re-orthonormalise: rows r_i <- r_i + 0.5 sum_j (delta_ij - r_i.r_j) r_j
        m00 = 0.5 * (1.0 - (r00 * r00 + r01 * r01 + r02 * r02))
        m11 = 0.5 * (1.0 - (r10 * r10 + r11 * r11 + r12 * r12))
        m22 = 0.5 * (1.0 - (r20 * r20 + r21 * r21 + r22 * r22))
        m01 = -0.5 * (r00 * r10 + r01 * r11 + r02 * r12)
        m02 = -0.5 * (r00 * r20 + r01 * r21 + r02 * r22)
        m12 = -0.5 * (r10 * r20 + r11 * r21 + r12 * r22)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
            r00 + m00 * r00 + m01 * r10 + m02 * r20,
            r01 + m00 * r01 + m01 * r11 + m02 * r21,
            r02 + m00 * r02 + m01 * r12 + m02 * r22,
            r10 + m01 * r00 + m11 * r10 + m12 * r20,
            r11 + m01 * r01 + m11 * r11 + m12 * r21,
            r12 + m01 * r02 + m11 * r12 + m12 * r22,
            r20 + m02 * r00 + m12 * r10 + m22 * r20,
            r21 + m02 * r01 + m12 * r11 + m22 * r21,
            r22 + m02 * r02 + m12 * r12 + m22 * r22,
        )
    return [px, py, pz, vx, vy, vz, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2]


def _benchmark(repeats: int = 5) -> None:
    """Wall time of a 60 s flight (750 controller steps of 0.08 s at sim_dt = 0.002,
    i.e. 30,000 substeps), including step() and measured_state() overhead."""
    import time

    cases = [
        ("ideal rates, no wind", QuadrotorParams(), None, None),
        (
            "rate lag + wind + noise",
            QuadrotorParams(rate_lag_tau=0.03),
            Wind(mean=(2.0, 1.0, 0.0), gust_std=1.0, seed=3),
            SensorNoise(pos_std=0.01, vel_std=0.02, acc_std=0.1, seed=4),
        ),
    ]
    rng = np.random.default_rng(1)
    cmds = [(9.81 + rng.normal(0.0, 0.5), rng.normal(0.0, 0.3, 3)) for _ in range(750)]
    for name, params, wind, noise in cases:
        best = math.inf
        for _ in range(repeats):
            quad = Quadrotor(params, wind=wind, noise=noise)
            t0 = time.perf_counter()
            for f, w in cmds:
                quad.step(f, w, 0.08)
                quad.measured_state()
            best = min(best, time.perf_counter() - t0)
        print(f"{name:24s} 60 s flight {best:.3f} s = {best / 30000 * 1e6:.2f} us/substep (best of {repeats})")


if __name__ == "__main__":
    _benchmark()
