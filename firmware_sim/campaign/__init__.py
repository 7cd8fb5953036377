"""Seeded robustness campaigns: many closed-loop flights over random paths, starts, wind,
sensor noise and model mismatch (specs -> run -> records -> aggregate -> report)."""
from .aggregate import aggregate
from .records import CAPTURE_M, COLUMNS, DIVERGE_FACTOR, TIMING_COLUMNS, record_from_flight
from .report import csv_text, markdown, write_outputs
from .run import Settings, fly_record, run_campaign, run_flight, simulate, vehicle_of
from .specs import KINDS, RATE_LAG_MIN, FlightSpec, build_path, flight_spec, spec_dict, start_position

__all__ = ["CAPTURE_M", "COLUMNS", "DIVERGE_FACTOR", "KINDS", "RATE_LAG_MIN", "TIMING_COLUMNS", "FlightSpec",
           "Settings", "aggregate", "build_path", "csv_text", "fly_record", "flight_spec",
           "markdown", "record_from_flight", "run_campaign", "run_flight", "simulate",
           "spec_dict", "start_position", "vehicle_of", "write_outputs"]
