"""The two-phase example's `[controller]` defaults and rules against the Rust controller's
(controller/src/params.rs), both read from the Rust side through `rubsim check`, not copied:
every default with its value and type, every rule with the values it refuses and its wording,
the keys that have a rule, and the order in which several broken rules are reported."""

import math
import re
import tomllib
import types

import pytest

from conftest import rubsim, two_phase

#: Values probed for every key, as TOML for `--set` and as Python for ``parameters``: both sides
#: of each rule (> 0 and ≥ 0 differ at 0), non-finite numbers, an integer, a value of the other type.
PROBES = [("-1.0", -1.0), ("0.0", 0.0), ("0", 0), ("inf", math.inf), ("nan", math.nan), ("true", True)]

#: The wording of a broken rule, after the key and the value (`controller.KEY` = VALUE: RULE).
RULE = r"`controller\.{key}` = \S+: (.+)"


@pytest.fixture
def scenario(tmp_path):
    """An active scenario with an empty [controller] table: every key at its Rust default."""
    path = tmp_path / "active-defaults.toml"
    path.write_text('mode = "active"\n\n[controller]\n')
    return path


def check(scenario, *settings) -> tuple[int, str]:
    """`rubsim check SCENARIO --set controller.KEY=VALUE …`: its exit code and its error."""
    args = [a for s in settings for a in ("--set", f"controller.{s}")]
    o = rubsim("check", scenario, *args, timeout=30)
    assert o.returncode in (0, 2), o.stderr
    return o.returncode, o.stderr.strip()


def rust_outcome(scenario, key, toml) -> str | None:
    """What `rubsim check` says of ``controller.KEY = toml``: None (accepted), the rule it
    breaks, or "wrong type"; a refusal always names the key."""
    code, error = check(scenario, f"{key}={toml}")
    if code == 0:
        return None
    assert f"`controller.{key}`" in error, (key, toml, error)
    m = re.search(RULE.format(key=key), error)
    if m:
        return m.group(1)
    assert "invalid type" in error, (key, toml, error)
    return "wrong type"


def python_outcome(key, value) -> str | None:
    """What the example's ``parameters`` says of ``controller.KEY = value``, as above."""
    module = two_phase()
    try:
        module.parameters(types.SimpleNamespace(**{key: value}))
    except module.ParamsError as e:
        m = re.fullmatch(RULE.format(key=key), str(e))
        assert m, (key, value, str(e))
        rule = m.group(1)
        return "wrong type" if rule in ("must be a number", "must be true or false") else rule
    return None


def test_the_python_defaults_are_the_rust_ones(tmp_path, scenario):
    """``two_phase.DEFAULTS`` is what `rubsim check --print` fills in for a [controller] table
    that is empty or absent: the same keys, each with the same value and type (a bool stays a
    bool, a number is a float); ``parameters`` of no table gives them."""
    absent = tmp_path / "active-no-controller.toml"
    absent.write_text('mode = "active"\n')
    python = two_phase().DEFAULTS
    for path in (scenario, absent):
        o = rubsim("check", path, "--print", timeout=30)
        assert o.returncode == 0, o.stderr
        rust = tomllib.loads(o.stdout)["controller"]
        assert sorted(rust) == sorted(python), path.name
        differences = [
            f"{key}: Rust {rust[key]!r}, Python {python[key]!r}"
            for key in rust
            if type(rust[key]) is not type(python[key]) or rust[key] != python[key]
        ]
        assert differences == [], path.name
    for table in (None, types.SimpleNamespace()):
        p = two_phase().parameters(table)
        assert p == python and [type(v) for v in p.values()] == [type(v) for v in python.values()]


def test_the_python_rules_are_the_rust_ones(scenario):
    """For every key of ``DEFAULTS`` and every probe value, `rubsim check --set` (exit code 2,
    the key named) and ``parameters`` (ParamsError) refuse the same values with the same rule;
    the keys Rust refuses -1 for are exactly those with a sign rule in ``RULES``, each rule refuses
    the value at its bound (0 for > 0, -1 for ≥ 0, nan for a finite-only rule on a signed
    parameter), and an unknown key is refused by both."""
    module = two_phase()
    rust, python = {}, {}
    for key in module.DEFAULTS:
        for toml, value in PROBES:
            rust[key, toml] = rust_outcome(scenario, key, toml)
            python[key, toml] = python_outcome(key, value)
    assert {k: f"Rust {rust[k]!r}, Python {python[k]!r}" for k in rust if rust[k] != python[k]} == {}
    ruled = {key for key, _, _ in module.RULES}
    assert len(ruled) == len(module.RULES) and ruled <= set(module.DEFAULTS)
    signed = {key for key, rule, _ in module.RULES if rule == "must be finite"}
    assert {key for key in module.DEFAULTS if rust[key, "-1.0"] not in (None, "wrong type")} == ruled - signed
    for key, rule, ok in module.RULES:
        bound = {"must be > 0": "0.0", "must be ≥ 0": "-1.0", "must be finite": "nan"}[rule]
        assert not (ok(float(bound)) and math.isfinite(float(bound))) and ok(1.0), key
        assert rust[key, bound] == python[key, bound] == rule, key
    code, error = check(scenario, "f_prem=10.0")
    assert code == 2 and "`controller.f_prem`: unknown field" in error, error
    with pytest.raises(module.ParamsError, match=r"`controller\.f_prem`: unknown field"):
        module.parameters(types.SimpleNamespace(f_prem=10.0))


def test_several_broken_rules_are_reported_in_the_rust_order(scenario):
    """With every rule broken at once, both sides name the same key first; that key mended, the
    same next one, and so on: ``RULES`` is in the order of ControllerParameters::validate."""
    module = two_phase()
    broken = [key for key, _, _ in module.RULES]
    # A rule on the sign is broken by -1, a finite-only one by nan.
    bad = {key: ("nan", math.nan) if rule == "must be finite" else ("-1.0", -1.0) for key, rule, _ in module.RULES}
    while broken:
        code, error = check(scenario, *(f"{key}={bad[key][0]}" for key in broken))
        assert code == 2, broken
        first = re.search(r"`controller\.(\w+)`", error).group(1)
        with pytest.raises(module.ParamsError) as e:
            module.parameters(types.SimpleNamespace(**{key: bad[key][1] for key in broken}))
        assert re.match(r"`controller\.(\w+)`", str(e.value)).group(1) == first == broken[0], error
        broken.remove(first)
    assert check(scenario) == (0, "")
