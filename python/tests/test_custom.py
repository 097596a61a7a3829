"""A user's controller's own parameters (issue 32, item 5): the scenario's
``[controller.custom]`` table reaches the controller's parameter file as it is, settable with
``--set controller.custom.KEY=VALUE``, and changes the run; ours ignore it."""

from conftest import ACTIVE, PYTHON_DIR, SHORT, rubsim, summary


def custom_controller(directory):
    """The PD template with its gains read from ``params.custom`` (defaults if absent)."""
    path = directory / "custom.py"
    path.write_text(
        "#!/usr/bin/env python3\n"
        "import sys\n"
        f"sys.path[:0] = [{str(PYTHON_DIR / 'examples')!r}]\n"
        "from centre import Centre\n\n\n"
        "class Custom(Centre):\n"
        "    def __init__(self, params):\n"
        "        super().__init__(params)\n"
        "        self.kp = getattr(params.custom, 'kp', self.kp)\n"
        "        self.kd = getattr(params.custom, 'kd', self.kd)\n\n\n"
        "sys.exit(Custom.main())\n"
    )
    path.chmod(0o755)
    return path


def test_a_custom_parameter_set_on_the_command_line_changes_the_run(tmp_path):
    controller = custom_controller(tmp_path)
    runs = {}
    for name, extra in [("default", []), ("same", ["--set", "controller.custom.kp=200.0"]),
                        ("softer", ["--set", "controller.custom.kp=50.0"])]:
        out = tmp_path / name
        o = rubsim("run", ACTIVE, *SHORT, *extra, "--out", out, "--controller", controller)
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
    # The Rust controller runs as before with a custom table it does not read.
    out = tmp_path / "rust"
    o = rubsim("run", ACTIVE, *SHORT, "--set", "controller.custom.kp=50.0", "--out", out)
    assert o.returncode == 0, o.stderr
    assert summary(out)["status"] == "ok"
