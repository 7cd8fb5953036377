"""`make bench` / `quadmpc bench`: time the generated per-axis MPC and the C flight step
against the report's solver, in one process run (docs/benchmark.md).

One seeded problem set (axis problems recorded from closed-loop flights, plus random states),
and for every solver the same problems:

1. the generated C, all four instances of the packaged drop (f64, f32: the report's cost;
   s64, s32: plus the flight jerk weight), timed in C by firmware/bench/bench_axis.c, built
   at -O2 and at -O3;
2. the Python API (``AxisMPC.solve`` per call, ``solve_batch``);
3. reference solvers from Python on a random subsample (CVXOPT, OSQP, DAQP, OSQP's generated
   C), each answer checked against ours by exact forward simulation of its jerk;
4. ``solve_batch`` throughput in one vs two worker processes;
5. the C flight step (guidance + 3 axis solves + thrust/rate map) timed in C by
   firmware/bench/bench_flight.c over recorded flight-step inputs, per path kind, at -O2 and
   -O3, and ``Controller.step`` from Python;
6. speed-up ratios within this run;
7. instruction counts per axis solve and per flight step with callgrind on fixed inputs.

Modules, in the order a run uses them:

    instances   the four instances (tags f64 f32 s64 s32), read from quadmpc.packaged
    flights     flight specs; recording flights through closed_loop.fly(on_step=...)
    problems    the seeded problem set
    formats     binary files shared with the C harnesses
    harness     build (object cache) and run the C harnesses
    osqp_codegen  OSQP's generated C as a reference
    timing      Python API, throughput, flight step (C and Controller.step)
    callgrind   instruction counts
    targets     ratios and the brief's goals
    report      bench.md, bench.json, latency.png
    run         run() and the command line (main)

The benchmark is a composition root like the CLI: it flies the simulator (firmware_sim) to
record the problems; the quadmpc runtime never imports it.
"""
