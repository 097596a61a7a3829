"""A user's controller's own parameters and studies of it (issue 32, item 5): the scenario's
``[controller.custom]`` table reaches the controller's parameter file as it is, settable with
``--set controller.custom.KEY=VALUE`` and variable in a study run with ``--controller``; ours
ignore it."""

from conftest import ACTIVE, EXAMPLES, REPO, SHORT, rubsim, summary

TEMPLATE = EXAMPLES / "centre.py"


def test_a_custom_parameter_set_on_the_command_line_changes_the_run(tmp_path):
    runs = {}
    for name, extra in [("default", []), ("same", ["--set", "controller.custom.kp=200.0"]),
                        ("softer", ["--set", "controller.custom.kp=50.0"])]:
        out = tmp_path / name
        o = rubsim("run", ACTIVE, *SHORT, *extra, "--out", out, "--controller", TEMPLATE)
        assert o.returncode == 0, o.stderr
        runs[name] = (out / "timeseries.csv").read_bytes()
    # The template's own kp given as a custom value gives its run; another kp another run.
    assert runs["same"] == runs["default"]
    assert runs["softer"] != runs["default"]
    params = (tmp_path / "softer" / "controller.toml").read_text()
    assert "[custom]" in params and "kp = 50.0" in params, params
    resolved = (tmp_path / "softer" / "scenario.toml").read_text()
    assert "[controller.custom]" in resolved, resolved


def test_custom_must_be_a_table_and_ours_ignore_it(tmp_path):
    o = rubsim("check", ACTIVE, "--set", "controller.custom=3.0")
    assert o.returncode == 2 and "custom" in o.stderr and "must be a table" in o.stderr, o.stderr
    out = tmp_path / "rust"
    o = rubsim("run", ACTIVE, *SHORT, "--set", "controller.custom.kp=50.0", "--out", out)
    assert o.returncode == 0, o.stderr
    assert summary(out)["status"] == "ok"


def test_a_study_varies_the_python_template_s_gains(tmp_path):
    """The shipped study's design, cut to two gains at one condition and 0.6 s runs."""
    shipped = (REPO / "studies" / "python-pd-gains.toml").read_text()
    cut = shipped.replace("values = [100.0, 200.0, 400.0]", "values = [100.0, 200.0]")
    cut = cut.replace("values = [0.5, 1.0, 2.0]", "values = [1.0]").replace("values = [10.0, 30.0]", "values = [30.0]")
    cut = cut.replace('[study]\n', '[study]\nset = ["unbalance.t_on=0.05", "timing.t_end=0.6", "metrics.steady_window=0.2"]\n', 1)
    cut = cut.replace('"../scenarios/', f'"{REPO}/scenarios/').replace('"../python/', f'"{REPO}/python/')
    assert f'controller = "{TEMPLATE}"' in cut, "the study file names the template as its controller"
    spec = tmp_path / "study.toml"
    spec.write_text(cut)
    out = tmp_path / "out"
    o = rubsim("study", spec, "--out", out, "--quiet", timeout=180)
    assert o.returncode == 0, o.stderr
    rows = [line.split(",") for line in (out / "study.csv").read_text().splitlines()]
    header, rows = rows[0], rows[1:]
    kp, peak = header.index("controller.custom.kp"), header.index("actuator.peak_current_a")
    template = {row[kp]: float(row[peak]) for row in rows if row[kp]}
    assert set(template) == {"100", "200"}, rows
    assert template["100"] != template["200"], "the gain changed nothing"
