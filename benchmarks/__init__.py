"""Benchmarks: volvis_ref against its anchors, same data, same process.

Run ``python -m benchmarks`` for every table, or ``python -m benchmarks
interpolate`` for one topic. Each ``bench_<topic>.py`` module exposes
``run(quick=False) -> list[Row]``.
"""
