"""The notebooks as committed read well without running: every cell that draws stores an image,
no stored output is an error, a warning or a library banner, the controls of 02 and 06 have saved
widget state, and the metadata is what JupyterLab would write itself (so opening a notebook does
not mark it modified). The outputs are those of ``make reproduce``'s full run."""

from __future__ import annotations

import json
import re

import pytest

from softgrasp.paths import repo_root

NOTEBOOKS = sorted((repo_root() / "notebooks").glob("0*.ipynb"))
DRAWS = re.compile(
    r"\b(plt\.(subplots|figure|show)|save_figure|plot_\w+|frame_overview|fig5|\w+_figure|Image)\("
)
BANNERS = ("Jupyter environment detected", "pybullet build time", "[Open3D", "Warning", "WARNING")
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def _load(path):
    return json.loads(path.read_text())


def _images(cell, state):
    """Images a code cell shows: its own outputs, and those of saved Output widgets it displays."""
    n = sum(1 for o in cell.get("outputs", []) if "image/png" in o.get("data", {}))
    for o in cell.get("outputs", []):
        view = o.get("data", {}).get(WIDGET_VIEW)
        if view:
            n += _widget_images(view["model_id"], state)
    return n


def _widget_images(model_id, state, seen=None):
    seen = seen if seen is not None else set()
    if model_id in seen or model_id not in state:
        return 0
    seen.add(model_id)
    s = state[model_id]["state"]
    n = sum(1 for o in s.get("outputs", []) if "image/png" in o.get("data", {}))
    for child in s.get("children", []):
        n += _widget_images(str(child).removeprefix("IPY_MODEL_"), state, seen)
    return n


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_notebook_reads_well(path):
    nb = _load(path)
    state = nb["metadata"].get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    assert (nb["nbformat"], nb["nbformat_minor"]) >= (4, 5)
    assert all(c.get("id") for c in nb["cells"]), "every cell has an id"
    assert nb["metadata"]["kernelspec"] == {
        "display_name": "Python 3 (ipykernel)",
        "language": "python",
        "name": "python3",
    }
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        for o in cell.get("outputs", []):
            assert o["output_type"] != "error", f"cell {i} stores an error"
            assert o.get("name") != "stderr", f"cell {i} stores stderr: {''.join(o['text'])[:200]}"
            text = "".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", ""))
            assert not any(b in text for b in BANNERS), f"cell {i} stores a banner: {text[:200]}"
        if DRAWS.search("".join(cell["source"])):
            assert _images(cell, state), f"cell {i} draws but stores no image"
        views = [
            o["data"][WIDGET_VIEW]
            for o in cell.get("outputs", [])
            if WIDGET_VIEW in o.get("data", {})
        ]
        for view in views:
            assert view["model_id"] in state, f"cell {i}: widget without saved state"
    if path.stem.startswith(("02", "06")):
        assert state, "controls with saved widget state"


#: What a notebook that reads the experiments' results names (loaders, files, folders).
READS_RESULTS = re.compile(
    r"load_rows|results_dir|ResultsFile|results_file|mean_poses|scenario_beliefs|noise_series"
    r"|sweep_series|delta_study|data/results"
)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_a_notebook_that_reads_results_says_so(path):
    """``make reproduce`` runs the notebooks that read no results beside the experiments: one that
    reads them must carry ``softgrasp.reads_results`` in its metadata, so that it waits."""
    from softgrasp.cli.notebooks import reads_results

    code = "".join("".join(c["source"]) for c in _load(path)["cells"] if c["cell_type"] == "code")
    if READS_RESULTS.search(code):
        assert reads_results(path), f"{path.name} reads results: flag softgrasp.reads_results"
