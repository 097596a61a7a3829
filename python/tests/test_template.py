"""The controller template of python/README.md (python/examples/centre.py): the page shows the
file as it is, it holds the ring off its stops on the whole reference scenario, and the base
class refuses a current that is not finite before it reaches the plant (issue 32, item 4)."""

import re

from conftest import ACTIVE, EXAMPLES, PYTHON_DIR, faulty_controller, rubsim, summary

TEMPLATE = EXAMPLES / "centre.py"


def test_the_readme_shows_the_template_file_as_it_is():
    page = (PYTHON_DIR / "README.md").read_text()
    block = re.search(r"```python\n(#!/usr/bin/env python3\n.*?)```", page, re.S)
    assert block and block.group(1) == TEMPLATE.read_text()


def test_the_template_keeps_the_ring_off_its_stops_on_the_reference_scenario(tmp_path):
    """The whole 8 s reference run: the proportional law the page showed before rested the ring
    on its stops in 43 152 of 80 000 periods, 2745 N peak, backward whirl."""
    out = tmp_path / "run"
    o = rubsim("run", ACTIVE, "--out", out, "--controller", TEMPLATE)
    assert o.returncode == 0, o.stderr
    s = summary(out)
    assert s["ring"]["stop_hit_periods"] == 0, s["ring"]
    assert s["whirl"]["contact"]["direction"] == "forward", s["whirl"]
    assert abs(s["whirl"]["contact"]["ratio_to_spin"] - 1.0) <= 0.02, s["whirl"]
    assert s["actuator"]["peak_current_a"] < 1.0, s["actuator"]


def test_a_current_that_is_not_finite_is_refused_before_it_is_sent(tmp_path):
    controller = faulty_controller(
        tmp_path,
        "nan.py",
        """
        command = super().step(frame)
        if frame.k == 70:
            command.current_x = float("nan")
        return command
        """,
    )
    out = tmp_path / "run"
    o = rubsim("run", ACTIVE, "--out", out, "--controller", controller,
               "--set", "unbalance.t_on=0.005", "--set", "timing.t_end=0.02", "--set", "metrics.steady_window=0.01")
    assert o.returncode == 1, o.stderr
    assert "the controller's step failed at k = 70: ValueError: step() returned current_x = nan" in o.stderr, o.stderr
    assert summary(out)["status"] == "failed"
