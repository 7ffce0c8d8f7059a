"""Record the outputs nbval compares, and only those.

Lessons are committed without outputs, except cells whose source starts with
``# NBVAL_CHECK_OUTPUT``: nbval (``--nbval-lax``) compares what those cells
print with what is stored. This script executes each given notebook in a fresh
kernel, keeps the text outputs of the marked cells (images and widget state
dropped, the marked cells numbered 1, 2, ... for nbval) and strips every other output, then writes
the notebook back in place.

    python tools/record_outputs.py lessons/source/*.ipynb
"""

from __future__ import annotations

import sys
from pathlib import Path

MARK = "# NBVAL_CHECK_OUTPUT"
TEXT_TYPES = ("text/plain",)


def _keep(output: dict, count: int) -> dict | None:
    if output.get("output_type") == "stream":
        return {"output_type": "stream", "name": output["name"], "text": output["text"]}
    if output.get("output_type") in ("execute_result", "display_data"):
        data = {k: v for k, v in output.get("data", {}).items() if k in TEXT_TYPES}
        if not data:
            return None
        kept = {"output_type": output["output_type"], "data": data, "metadata": {}}
        if output["output_type"] == "execute_result":
            kept["execution_count"] = count
        return kept
    return None


def record(path: Path) -> None:
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    executed = nbformat.read(path, as_version=4)
    NotebookClient(executed, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    count = 0
    for cell, done in zip(nb.cells, executed.cells):
        if cell.cell_type != "code":
            continue
        cell.execution_count = None
        cell.outputs = []
        if cell.source.lstrip().startswith(MARK):
            # nbval needs a count on a cell with stored outputs; number them 1, 2, ...
            count += 1
            cell.outputs = [nbformat.from_dict(o)
                            for o in (_keep(o, count) for o in done.outputs) if o]
            cell.execution_count = count if cell.outputs else None
    nb.metadata.pop("widgets", None)
    nbformat.write(nb, path)
    print(f"recorded {path}")


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    for name in argv:
        record(Path(name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
