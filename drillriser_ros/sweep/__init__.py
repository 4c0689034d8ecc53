"""Load-case sweeps: the paper's parameter studies as many runs of the same engine.

* :mod:`.spec` — reading and validating a sweep file and expanding it into cases (pure);
* :mod:`.plan` — from a sweep file on disk to the list of tasks to run (reads the files);
* :mod:`.execute` — running one case (static / simulate / modes) into plain result data;
* :mod:`.runner` — running every case on Dask distributed, with resume and progress;
* :mod:`.tables` — per-case result files and the tidy result tables (pandas).

The command line is ``drillriser sweep SWEEP.yaml --out DIR`` and ``drillriser report DIR``
(see docs/sweeps.md).
"""
