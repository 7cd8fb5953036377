"""The airframes of the comparison, with limits as a researcher takes them from the spec
sheet (not the conservative ones firmware_sim.rotorpy_plant gives its tests)."""
from __future__ import annotations

from dataclasses import dataclass

from firmware_sim.rotorpy_plant import AIRFRAMES, G, physical_f_max
from quadmpc import Vehicle

#: thrust at 90 % rotor speed: thrust goes with the square of the rotor speed
SPEED_SHARE = 0.9


@dataclass(frozen=True)
class Airframe:
    name: str           # firmware_sim.rotorpy_plant.AIRFRAMES key
    label: str
    vehicle: Vehicle    # the limits quadmpc is given
    rate_tau: float | None   # RotorPy rate loop time constant, s (None: as shipped)


def spec_vehicle(name: str, omega_max: float) -> Vehicle:
    f_max = SPEED_SHARE ** 2 * physical_f_max(AIRFRAMES[name].params)
    return Vehicle(f_min=5.0, f_max=f_max, omega_max=omega_max, g=G, v_max_xy=3.0, v_max_z=2.0)


AIRFRAMES_SPEC = {
    # RotorPy ships the Hummingbird's rate gain k_w = 1 (a 1 s loop): set for a 20 ms loop
    "hummingbird": Airframe("hummingbird", "Hummingbird (20 ms rate loop)",
                            spec_vehicle("hummingbird", 20.0), 0.020),
    "crazyflie": Airframe("crazyflie", "Crazyflie (rate loop as shipped)",
                          spec_vehicle("crazyflie", 10.0), None),
}
