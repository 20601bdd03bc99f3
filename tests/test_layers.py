"""The package's layers run one way: a module imports only from its own layer and the layers below.

    foundations (geometry, params, models, io, camera, paths, native, errors, configs, results)
      -> perception, sim (side by side: neither imports the other)
      -> calibration (checkerboard calibration in the simulated scene)
      -> trial, viz (side by side: viz draws what it is handed, trial never draws)
      -> experiments (may call viz)
      -> cli, notebook

Every import of every module is read with ``ast`` (also those inside functions), relative imports
resolved. ``SOFTGRASP_LAYERS_ROOT`` points the check at another copy of the package (a checkout of
an older commit, say) without importing it.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

import softgrasp

ROOT = Path(os.environ.get("SOFTGRASP_LAYERS_ROOT") or Path(softgrasp.__file__).parent)

#: Rank of each top-level name of the package; a module may import ranks at or below its own,
#: except across the side-by-side pairs of ``APART``. The package itself (``__version__``) and
#: ``errors`` (the exception for input a user can fix) are foundations.
RANK = {
    **dict.fromkeys(
        ("", "geometry", "params", "models", "io", "bop", "camera", "paths", "native", "errors"),
        0,
    ),
    **dict.fromkeys(("configs", "results"), 0),
    **dict.fromkeys(("perception", "sim"), 1),
    "calibration": 2,
    **dict.fromkeys(("trial", "viz"), 3),
    "experiments": 4,
    **dict.fromkeys(("cli", "notebook"), 5),
}
APART = ({"perception", "sim"}, {"trial", "viz"})


def module_names(root: Path) -> dict[str, Path]:
    """Every module below ``root`` by dotted name relative to the package ("" for the package)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imported(name: str, path: Path, modules: dict[str, Path]) -> list[tuple[int, str]]:
    """(line, dotted name relative to the package) of every softgrasp module ``name`` imports."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = [p for p in package if p]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                up = node.level - 1
                assert up <= len(package), f"{path}:{node.lineno}: import beyond the package"
                here = package[: len(package) - up]
                base = ["softgrasp", *here, *(node.module.split(".") if node.module else [])]
            else:
                base = node.module.split(".")
            stem = ".".join(base)
            # "from pkg import sub" imports the module pkg.sub when there is one.
            targets = [
                f"{stem}.{a.name}" if _relative(f"{stem}.{a.name}") in modules else stem
                for a in node.names
            ]
        else:
            continue
        for t in targets:
            if t == "softgrasp" or t.startswith("softgrasp."):
                found.append((node.lineno, _relative(t)))
    return found


def _relative(dotted: str) -> str:
    return dotted.removeprefix("softgrasp").removeprefix(".")


def _top(name: str) -> str:
    return name.split(".")[0]


def violations(root: Path = ROOT) -> list[str]:
    """Every import that runs up the layers or across a side-by-side pair, as "file:line: a -> b"."""
    modules = module_names(root)
    unknown = sorted({_top(n) for n in modules} - set(RANK))
    assert not unknown, f"give these top-level names a layer in RANK: {unknown}"
    out = []
    for name, path in modules.items():
        here = _top(name)
        for line, target in sorted(set(imported(name, path, modules))):
            there = _top(target)
            if there == here:
                continue
            if RANK[there] > RANK[here] or {here, there} in APART:
                out.append(f"{path.relative_to(root)}:{line}: {here} -> {there} ({target})")
    return out


def test_layers_import_only_downwards():
    bad = violations()
    assert not bad, "imports that run up the layers:\n" + "\n".join(bad)


#: The one params module imported from itself: the in-air study's numbers, which the tabletop
#: results' fingerprint must not cover (``params/inair.py``).
PARAMS_OWN_PATH = {"params.inair"}


def test_params_has_one_import_path():
    """The params package's submodules are for reading: every importer takes ``softgrasp.params``
    (but for ``PARAMS_OWN_PATH``, which ``softgrasp.params`` does not import)."""
    modules = module_names(ROOT)
    bad = [
        f"{path.relative_to(ROOT)}:{line}: {target}"
        for name, path in modules.items()
        if _top(name) != "params"
        for line, target in imported(name, path, modules)
        if target.startswith("params.") and target not in PARAMS_OWN_PATH
    ]
    own = [t for _, t in imported("params", ROOT / "params" / "__init__.py", modules)]
    assert not set(own) & PARAMS_OWN_PATH, "softgrasp.params must not import params.inair"
    assert not bad, "import params, not its submodules:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "source, expected",
    [
        ("from ..experiments.stats import wilson", ["viz -> experiments (experiments.stats)"]),
        ("from ..trial import run", ["viz -> trial (trial.run)"]),
        ("import softgrasp.cli", ["viz -> cli (cli)"]),
        ("def f():\n    from .. import notebook", ["viz -> notebook (notebook)"]),
        ("from ..sim.hand_rig import R_DOWN\nfrom ..results.stats import wilson", []),
        ("from . import frames", []),
    ],
)
def test_the_check_sees_imports_up_and_lets_those_down_pass(tmp_path, source, expected):
    for folder in ("viz", "experiments", "trial", "cli", "sim", "results"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "__init__.py").write_text("")
    for module in ("trial/run.py", "viz/frames.py", "sim/hand_rig.py", "results/stats.py"):
        (tmp_path / module).write_text("")
    (tmp_path / "__init__.py").write_text("")
    (tmp_path / "notebook.py").write_text("")
    (tmp_path / "viz" / "drawing.py").write_text(source + "\n")
    got = [v.split(": ", 1)[1] for v in violations(tmp_path)]
    assert got == expected
