"""One case flown by one controller, bounded in time: a run that leaves the reference by
more than DIVERGED_M (plus twice its initial distance), goes non-finite, or makes the
controller refuse its input stops there and is reported as diverged."""
from __future__ import annotations

import math
import time

import numpy as np

from firmware_sim.rotorpy_plant import AIRFRAMES, INNER_DT, RotorPyPlant

from .airframes import AIRFRAMES_SPEC
from .pilots import QuadmpcPilot, SE3Pilot

DIVERGED_M = 5.0
PILOTS = ("quadmpc", "SE3")


def _yaw(R) -> float:
    return math.atan2(R[1, 0], R[0, 0])


def fly(pilot_name: str, airframe: str, task, seed: int = 0) -> dict:
    """The flight's log, every physics step (INNER_DT): t, p, reference p and yaw, yaw, and
    the plant's clipped-step count; ``diverged`` (None or the reason) and its time."""
    spec = AIRFRAMES_SPEC[airframe]
    traj = task.trajectory()
    p0, v0 = task.start(traj)
    if pilot_name == "quadmpc":
        pilot = QuadmpcPilot(spec.vehicle, task, seed)
    else:
        pilot = SE3Pilot(AIRFRAMES[airframe].params, task, seed)
    plant = RotorPyPlant(airframe, p0=tuple(p0), rate_tau=spec.rate_tau,
                         mass_scale=task.mass_scale, wind=task.wind,
                         abstraction=pilot.abstraction,
                         imu_noise=getattr(pilot, "imu_noise", None), seed=seed)
    plant.state["v"] = v0.copy()
    hold = max(1, round(pilot.period / INNER_DT))
    bound = DIVERGED_M + 2.0 * float(np.linalg.norm(p0 - traj.update(0.0)["x"]))
    n = round(task.duration / INNER_DT)
    t_log, p_log, ref_log, yaw_log, ref_yaw_log = [], [], [], [], []
    diverged, t_diverged = None, None
    control = plant.control
    wall = time.perf_counter()
    for k in range(n):
        t = k * INNER_DT
        flat = traj.update(t)
        ref = np.asarray(flat["x"], float)
        err = float(np.linalg.norm(plant.p - ref))
        if not (math.isfinite(err) and np.all(np.isfinite(plant.state["q"]))):
            diverged, t_diverged = "state not finite", t
            break
        if err > bound:
            diverged, t_diverged = f"{err:.0f} m from the reference", t
            break
        if k % hold == 0:
            try:
                control = pilot.control(t, plant, flat)
            except ValueError as exc:          # quadmpc refuses a state beyond its range
                diverged, t_diverged = f"controller refused: {exc}", t
                break
        t_log.append(t)
        p_log.append(plant.p.copy())
        ref_log.append(ref)
        yaw_log.append(_yaw(plant.R))
        ref_yaw_log.append(float(flat["yaw"]) if task.yaw is None else task.yaw)
        plant.step_control(control, INNER_DT)
    return {"pilot": pilot_name, "airframe": airframe, "task": task.name,
            "period_s": pilot.period, "t": np.array(t_log), "p": np.array(p_log).reshape(-1, 3),
            "ref": np.array(ref_log).reshape(-1, 3), "yaw": np.array(yaw_log),
            "ref_yaw": np.array(ref_yaw_log), "p0": p0,
            "target": np.asarray(traj.update(0.0)["x"], float),
            "clipped_steps": plant.clipped_steps, "physics_steps": plant.physics_steps,
            "diverged": diverged, "t_diverged": t_diverged,
            "wall_s": time.perf_counter() - wall}
