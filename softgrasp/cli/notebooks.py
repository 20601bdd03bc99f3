"""``softgrasp notebooks``: execute the numbered notebooks in full mode and keep their outputs.

Each notebook runs in its own kernel (``nbclient``), from the ``notebooks/`` folder, a few at a
time. Notebooks whose metadata says ``softgrasp.reads_results`` draw the experiments' results; the
others can run beside ``softgrasp reproduce`` (``--without-results``), on the cores its trials
leave idle. A notebook is written back only when its outputs changed: the comparison leaves out what
differs between two runs of the same code (the execution timestamps, the widgets' random model ids
and the times printed in ``took 0.5 s``-like phrases), so that rerunning ``make reproduce`` on the
same results leaves git clean.
"""

from __future__ import annotations

import json
import os
import re
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from ..errors import InputError
from .reproduce import add_workers, positive_int

WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
#: What differs between two runs of the same code, as printed: a duration ("0.49 s", "12 ms",
#: "3.1 min"), a stage timings dict ("timings [ms]: {...}") and a CPU cost ("CPU s per simulated
#: s: free 0.03, holding 0.11").
VOLATILE = re.compile(
    r"\b\d+(\.\d+)?\s?(ms|s|min)\b"
    r"|timings \[ms\]: \{[^}]*\}"
    r"|CPU s per simulated s:[^\\]*"
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "notebooks",
        help="execute the numbered notebooks in full mode, writing back those whose outputs changed",
        description="Execute notebooks (default: every notebooks/0*.ipynb) in full mode "
        "(SOFTGRASP_QUICK=0), each in its own kernel, and write a notebook back only when its "
        "outputs changed. A cell that fails or runs longer than --timeout fails its notebook.",
    )
    p.add_argument("notebook", nargs="*", type=Path, help="notebooks to run (default: all)")
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--with-results",
        action="store_true",
        help="only the notebooks that read the experiments' results (metadata softgrasp."
        "reads_results): what must wait for softgrasp reproduce",
    )
    which.add_argument(
        "--without-results",
        action="store_true",
        help="only the notebooks that read no results: what can run beside softgrasp reproduce",
    )
    add_workers(p, "notebooks run at once")
    p.add_argument(
        "--timeout",
        type=positive_int,
        default=900,
        metavar="S",
        help="seconds a cell may run (default 900)",
    )
    p.set_defaults(func=run)


def reads_results(path: Path) -> bool:
    """Whether notebook ``path`` reads the experiments' results: its metadata
    ``softgrasp.reads_results`` (``tests/test_notebooks_stored.py`` checks that the others name no
    results file or loader)."""
    nb = json.loads(Path(path).read_text())
    return bool(nb["metadata"].get("softgrasp", {}).get("reads_results", False))


def comparable(nb: dict) -> str:
    """The notebook's outputs and widget states as text, without what differs between two runs of
    the same code: execution timestamps, the widgets' random model ids (the states are compared as
    a sorted list) and what ``VOLATILE`` matches."""
    cells = [
        {"source": c["source"], "outputs": c.get("outputs", [])}
        for c in nb["cells"]
        if c["cell_type"] == "code"
    ]
    state = nb["metadata"].get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    states = sorted(_without_ids(json.dumps(s, sort_keys=True)) for s in state.values())
    text = _without_ids(json.dumps(cells, sort_keys=True)) + "\n".join(states)
    return VOLATILE.sub("VOLATILE", text)


def _without_ids(text: str) -> str:
    return re.sub(r"[0-9a-f]{32}", "MODEL_ID", text)


def execute(path: Path, timeout: int) -> tuple[Path, bool, float]:
    """Run notebook ``path`` in full mode; write it back if its outputs changed. (path, whether
    it was written, seconds)."""
    import nbformat
    from nbclient import NotebookClient

    os.environ["SOFTGRASP_QUICK"] = "0"
    t0 = time.perf_counter()
    nb = nbformat.read(path, as_version=4)
    old = comparable(json.loads(nbformat.writes(nb)))
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        record_timing=False,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    for cell in nb.cells:  # what earlier runs recorded
        cell.get("metadata", {}).pop("execution", None)
    changed = comparable(json.loads(nbformat.writes(nb))) != old
    if changed:
        nbformat.write(nb, path)
    return path, changed, time.perf_counter() - t0


def run(args) -> int:
    from ..paths import repo_root

    paths = args.notebook or sorted((repo_root() / "notebooks").glob("0*.ipynb"))
    missing = [p for p in paths if not Path(p).is_file()]
    if missing:
        raise InputError(f"no notebook {missing[0]}")
    if args.with_results or args.without_results:
        paths = [p for p in paths if reads_results(p) == args.with_results]
    failed = []
    with ProcessPoolExecutor(min(args.workers, len(paths))) as pool:
        futures = {pool.submit(execute, Path(p).resolve(), args.timeout): p for p in paths}
        for fut in as_completed(futures):
            try:
                path, changed, seconds = fut.result()
            except Exception as e:  # the notebook's own failure: name it, run the others
                failed.append(futures[fut])
                print(f"{futures[fut]}: failed: {str(e).strip().splitlines()[-1][:300]}")
                continue
            what = "outputs changed, written" if changed else "outputs as stored, left as it is"
            print(f"{path.relative_to(repo_root())}: {what} ({seconds:.0f} s)")
    if failed:
        print(f"{len(failed)} of {len(paths)} notebooks failed: {', '.join(map(str, failed))}")
        return 1
    return 0
