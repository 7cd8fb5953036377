"""Side-by-side flights of quadmpc and RotorPy's SE3Control on the same RotorPy tasks and
airframes (docs/flight.md, "Side by side with RotorPy's SE3 controller").

    python -m quadmpc_tools.flight_peers [--quick] [--out DIR] [--jobs N]

Modules: ``airframes`` (the spec limits and the plants), ``tasks`` (the cases), ``pilots``
(the two controllers behind one interface), ``flights`` (one case flown, bounded in time),
``metrics`` (a flight's figures and which controller did better), ``report`` (table, figure,
stamp), ``run`` (the command line and the process pool)."""
