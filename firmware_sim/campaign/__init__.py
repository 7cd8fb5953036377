"""Seeded robustness campaigns: many closed-loop flights over random airframes, paths,
starts, wind, sensor noise and model mismatch (specs -> run -> records -> aggregate -> report;
checkpoint: resume by index; dask_backend: the flights on a Dask cluster)."""
from .aggregate import aggregate, controller_source, verdict
from .checkpoint import Checkpoint
from .records import CAPTURE_M, COLUMNS, DIVERGE_FACTOR, HEALTH, TIMING_COLUMNS, record_from_flight
from .report import csv_text, markdown, write_outputs
from .run import (Settings, fly_record, run_campaign, run_flight, simulate, spec_of,
                  vehicle_of)
from .specs import (AIRFRAMES, CUSTOM_AIRFRAME, DRAG_RANGE, KINDS, RATE_LAG_MAX, RATE_LAG_MIN,
                    THRUST_HEADROOM, THRUST_SCALE_MAX, FlightSpec, airframe_of, build_path,
                    flight_spec, spec_dict, start_position, thrust_scale_range)

__all__ = ["AIRFRAMES", "CAPTURE_M", "COLUMNS", "CUSTOM_AIRFRAME", "Checkpoint", "DIVERGE_FACTOR",
           "DRAG_RANGE", "HEALTH", "KINDS", "RATE_LAG_MAX", "RATE_LAG_MIN", "THRUST_HEADROOM",
           "THRUST_SCALE_MAX", "TIMING_COLUMNS", "FlightSpec", "Settings", "aggregate",
           "airframe_of", "build_path", "controller_source", "csv_text", "fly_record",
           "flight_spec", "markdown", "record_from_flight", "run_campaign", "run_flight", "simulate", "spec_dict",
           "spec_of", "start_position", "thrust_scale_range", "vehicle_of", "verdict",
           "write_outputs"]
