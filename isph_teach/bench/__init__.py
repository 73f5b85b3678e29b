"""Benchmarks and scans: ``python -m isph_teach.bench SUITE`` (also ``isph-teach bench SUITE``).

Suites write a CSV, a PNG and ``machine.json`` under ``runs/bench/`` (or ``--out``; the
committed results in ``data/bench/`` are refreshed only with ``--out data/bench``):

* ``stability`` — where each scheme stays bounded, scanning CFL, delta, alpha, resolution
  and viscosity on hydrostatic, dambreak and taylor-green, and the resolution (16-128) of
  the dam break that hits a wall, to T = 8 (:mod:`.stability`);
* ``cost`` — microseconds per fluid (and per total) particle-step, split by phase, against
  N and on 1 and all threads (:mod:`.cost`);
* ``ppe`` — iterations and time to a tolerance for each pressure system, solver and
  preconditioner on one particle configuration (:mod:`.ppe`);
* ``tradeoff`` — error versus wall time across resolution, CFL and PPE tolerance, with the
  Pareto front of each case (:mod:`.tradeoff`);
* ``peer`` — the dam break against PySPH 1.0b2 (SISPH at four steps and WCSPH, serial and
  OpenMP) in its own environment (``--setup-peer`` makes ``.peer-venv``): loop time per
  simulated second at equal front accuracy, and both fronts against the references; it
  refuses to report from busy cores (:mod:`.peer`);
* ``impact`` — the pressure on the far wall of a dam break at impact (suction, first peak,
  plateau) over resolution, for delta-isph as the paper gives it and with its three scheme
  options (:mod:`.impact`);
* ``matrix-free`` — one product with the assembled pressure matrix against its matrix-free
  application over the neighbour pairs, and what a step of each costs with the assembly
  (CSV only, :mod:`.matrix_free`).

Runs go through :func:`.sweep.sweep`, which accepts any ``concurrent.futures.Executor``.
"""
