import re

from softgrasp import __version__
from softgrasp.experiments.provenance import code_text, fingerprint, provenance, trial_modules

SOURCE = '''"""Module docstring."""

import math  # a comment


def area(r):
    """The area of a circle of radius r (m), m^2."""
    # the formula
    return math.pi * r**2


class Disc:
    """A disc.

    Over two lines.
    """

    x = "not a docstring"
'''


def test_code_text_keeps_code_and_drops_docstrings_comments_and_blank_lines():
    assert code_text(SOURCE).splitlines() == [
        "import math",
        "def area(r):",
        "    return math.pi * r**2",
        "class Disc:",
        '    x = "not a docstring"',
    ]


def test_documentation_edits_leave_the_code_text_as_it_is_and_code_edits_do_not():
    edited_docs = SOURCE.replace("Module docstring.", "Another text.").replace(
        "# the formula", "# pi r squared"
    )
    assert code_text(edited_docs) == code_text(SOURCE)
    assert code_text(SOURCE.replace("r**2", "r * r")) != code_text(SOURCE)


def test_the_fingerprint_covers_the_trial_code_and_not_what_only_draws_or_parses():
    modules = trial_modules()
    for needed in ("softgrasp.trial.run", "softgrasp.sim.hands", "softgrasp.params"):
        assert needed in modules
    assert not [m for m in modules if m.startswith(("softgrasp.viz", "softgrasp.cli"))]
    assert "softgrasp.notebook" not in modules


def test_provenance_is_the_version_and_twelve_hex_digits():
    assert re.fullmatch(r"[0-9a-f]{12}", fingerprint())
    assert provenance() == f"{__version__}+{fingerprint()}"
