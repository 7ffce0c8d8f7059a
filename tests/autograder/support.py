"""Shared helpers of the autograder tests: paths and sandbox runs in parallel."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
ATTACKS = Path(__file__).resolve().parent / "attacks"


def run_parallel(fn, items, jobs: int = 2) -> list:
    """``[fn(item) for item in items]`` with ``jobs`` threads (each launches sandboxes)."""
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(fn, items))
