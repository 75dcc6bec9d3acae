"""The README's figures are the code's: the commands it documents with a number are run (the cheap ones) and
give that number to the digits printed."""

import re

import pytest

from gaas_ros.cli import main
from paths import ROOT

README = (ROOT / "README.md").read_text()


def _documented(command: str) -> str:
    """The comment after `./run gaas COMMAND` in the README's examples."""
    m = re.search(r"^\./run gaas " + re.escape(command) + r"\s+#\s*(.+)$", README, re.M)
    assert m, f"the README documents no `./run gaas {command}`"
    return m.group(1)


def _digits(text: str) -> tuple[float, int]:
    number = re.search(r"(\d+\.\d+)", text).group(1)
    return float(number), len(number.split(".")[1])


@pytest.mark.slow
def test_the_flagship_rate(capsys):
    value, places = _digits(_documented("synthesize config/case_study_1_synthesis.yaml").split("≤", 1)[1])
    assert main(["synthesize", str(ROOT / "config/case_study_1_synthesis.yaml")]) == 0
    rate = float(re.search(r"admissible ‖dû/dt‖ = ([\d.]+)", capsys.readouterr().out).group(1))
    assert round(rate, places) == value


@pytest.mark.slow
def test_the_case_study_step(capsys):
    value, places = _digits(_documented("max-step config/case_study_1.yaml"))
    assert main(["max-step", str(ROOT / "config/case_study_1.yaml")]) == 0
    h = float(re.search(r"h\* = ([\d.e+-]+) s", capsys.readouterr().out).group(1))
    assert round(h, places) == value
