"""Codegen options and instance dirs (docs/reliability.md, "The argument layer and bounded file reads").

The generator's options are checked against both precisions' ranges before anything is
written; every codegen failure is one line and leaves no drop behind. ``quadmpc.load`` checks
a drop on every call (cache hit or not): model.json's fields by type, the sources against the
content hash, model.json against the compiled library and the copy the binding was built
with; a broken cache entry is rebuilt. Each class is tested on generated variants and on
its named examples.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

import quadmpc
from quadmpc import instance as qi
from quadmpc_codegen.spec import WEIGHT_RANGE, DropSpec, Weights
from quadmpc_tools.cli import main

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
WEIGHT_KEYS = ("position", "velocity", "acceleration", "jerk")
#: values of every kind a weight may be given as
ANY_VALUE = st.one_of(
    st.floats(), st.integers(-10**400, 10**400), st.sampled_from([10**400, 2**2000, 1e80,
                                                                  1e300, 3.5e38, 1e-300,
                                                                  5e-324, -0.0, 0.0]),
    st.booleans(), st.text(max_size=4), st.none(), st.complex_numbers(max_magnitude=10))


def weight_ok(key: str, value) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        x = float(value)
    except OverflowError:
        return False
    lo, hi = WEIGHT_RANGE
    ok = math.isfinite(x) and (x == 0 or lo <= x <= hi) and x >= 0
    return ok and not (key == "position" and x == 0)


# ------------------------------------------------------------------ codegen: the weights

@SETTINGS
@given(key=st.sampled_from(WEIGHT_KEYS), value=ANY_VALUE)
def test_a_weight_is_in_both_precisions_range_or_refused(key, value):
    """Weights: the value as the float it is, or ValueError naming the weight (never
    OverflowError, never TypeError)."""
    try:
        w = Weights(**{key: value})
    except ValueError as exc:
        assert f"weight {key}" in str(exc) and not weight_ok(key, value)
    else:
        assert weight_ok(key, value)
        got = w.as_dict()[key]
        assert type(got) is float and got == float(value)


@SETTINGS
@given(value=ANY_VALUE)
def test_the_jerk_floor_is_in_range_or_refused(value):
    try:
        spec = DropSpec(name="m", horizon=3, dt=0.1, jerk_floor=value)
    except ValueError as exc:
        assert str(exc).startswith("jerk_floor ") and not weight_ok("jerk", value)
    else:
        assert weight_ok("jerk", value) and spec.jerk_floor == float(value)


def test_a_huge_int_weight_is_a_value_error():
    with pytest.raises(ValueError, match="weight position"):
        Weights(10**400)


def _codegen(tmp_path, *args, env=None):
    out = tmp_path / "drop"
    result = CliRunner().invoke(main, ["codegen", "--out", str(out), "--name", "m",
                                       "--horizon", "3", "--dt", "0.1", *args], env=env)
    return result, out


def _one_error_line(result) -> str:
    lines = [ln for ln in result.output.splitlines() if ln.startswith("Error:")]
    assert len(lines) == 1 and "Traceback" not in result.output, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return lines[0]


@pytest.mark.parametrize("args, option", [
    (["--w-velocity", "1e80"], "--w-velocity"),
    (["--w-acceleration", "1e13"], "--w-acceleration"),
    (["--w-jerk", "1e-13"], "--w-jerk"),
    (["--w-position", "1e300"], "--w-position"),
    (["--jerk-floor", "1e300"], "--jerk-floor"),
    (["--jerk-floor", "1e-20"], "--jerk-floor"),
    (["--w-position", "0", "--w-jerk", "1"], "--w-position"),
])
def test_codegen_refuses_weights_up_front_naming_the_option(tmp_path, args, option):
    result, out = _codegen(tmp_path, *args)
    line = _one_error_line(result)
    assert result.exit_code == 2 and option in line
    assert not out.exists()
    if option == "--w-position" and args[1] == "0":
        assert "does not depend on the target" in line


@SETTINGS
@given(key=st.sampled_from(WEIGHT_KEYS), exponent=st.integers(-320, 308))
def test_codegen_weight_options_by_magnitude(tmp_path, key, exponent):
    """Any magnitude: refused naming the option (exit 2, nothing written) or in range (not
    generated here: the refusal is the option check, before CasADi)."""
    value = f"1e{exponent}"
    from quadmpc_codegen.spec import check_weight
    if weight_ok(key, float(value)):
        assert check_weight(key, float(value)) == float(value)
        return
    result, out = _codegen(tmp_path, f"--w-{key}", value)
    assert result.exit_code == 2 and f"--w-{key}" in _one_error_line(result)
    assert not out.exists()


def test_weights_at_the_range_ends_write_finite_c(tmp_path):
    """The ends of the window give finite constants in both precisions, or a refusal naming
    the instance (never an inf literal)."""
    from quadmpc_codegen import emit

    lo, hi = WEIGHT_RANGE
    for weights, dt in (({"velocity": hi}, 0.1), ({"position": hi, "jerk": lo}, 1e-4),
                        ({"position": lo, "velocity": hi}, 10.0), ({"position": lo}, 10.0)):
        spec = DropSpec(name="m", horizon=3, dt=dt, costs={"m": Weights(**weights)})
        try:
            files, _ = emit.render(spec)
        except ValueError as exc:
            assert str(exc).startswith("instance m_f") and "precision's range" in str(exc)
            continue
        for rel, text in files.items():
            assert "inf.0f" not in text and "nan.0f" not in text, rel


# ------------------------------------------------------------------ codegen: failures

def test_bind_without_a_compiler_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADMPC_CACHE", str(tmp_path / "cache"))
    result, out = _codegen(tmp_path, "--bind", "--w-jerk", "3e-4",
                           env={"CC": "/nonexistent/cc", "QUADMPC_CACHE": str(tmp_path / "cache")})
    line = _one_error_line(result)
    assert result.exit_code == 1 and "--bind" in line and "/nonexistent/cc" in line
    assert not out.exists()
    assert not any((tmp_path / "cache").glob("_quadmpc_m_*"))


def test_bind_into_an_existing_drop_keeps_it(tmp_path, monkeypatch):
    cache = str(tmp_path / "cache")
    result, out = _codegen(tmp_path, "--w-jerk", "2e-4")
    assert result.exit_code == 0, result.output
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    result, _ = _codegen(tmp_path, "--bind", "--w-jerk", "4e-4",
                         env={"CC": "/nonexistent/cc", "QUADMPC_CACHE": cache})
    assert result.exit_code == 1
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("out", ["/dev/null/x", "/proc/version/x"])
def test_module_codegen_into_an_unwritable_out_is_one_line(out):
    proc = subprocess.run([sys.executable, "-m", "quadmpc_codegen", "--out", out],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert out in proc.stderr


# ------------------------------------------------------------------ instance dirs

@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A binding cache of this module's own (entries are built and broken here)."""
    path = tmp_path_factory.mktemp("cache")
    old = os.environ.get("QUADMPC_CACHE")
    os.environ["QUADMPC_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("QUADMPC_CACHE", None)
    else:
        os.environ["QUADMPC_CACHE"] = old


@pytest.fixture(scope="module")
def genuine(tmp_path_factory, cache):
    """A small drop of its own, bound once (its entry in the module's cache)."""
    from quadmpc_codegen import emit

    out = tmp_path_factory.mktemp("drops") / "genuine"
    spec = DropSpec(name="idirs", horizon=3, dt=0.1,
                    costs={"idirs": Weights(position=1.0, velocity=0.02, jerk=2e-4)})
    emit.generate(out, spec)
    quadmpc.load(out)
    return out


def _copy(src: Path, dst: Path) -> Path:
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    return dst


def _refused(path, *needles):
    with pytest.raises(quadmpc.DropError) as info:
        quadmpc.load(path)
    text = str(info.value)
    assert "\n" not in text and all(n in text for n in needles), text
    return text


def test_a_packaged_copy_flies_with_its_cost(tmp_path):
    drop = tmp_path / "pk"
    assert CliRunner().invoke(main, ["codegen", "--packaged", "--out", str(drop)]).exit_code == 0
    for cost in ("report", "smooth"):
        result = CliRunner().invoke(main, ["sim", "--instance", str(drop), "--cost", cost,
                                           "--duration", "0.4", "--out",
                                           str(tmp_path / f"out-{cost}")])
        assert result.exit_code == 0, result.output
        summary = json.loads((tmp_path / f"out-{cost}" / "summary.json").read_text())
        assert summary["cost"] == cost
    result = CliRunner().invoke(main, ["sim", "--instance", str(drop), "--duration", "0.4",
                                       "--out", str(tmp_path / "out-none")])
    assert result.exit_code == 2 and "--cost" in _one_error_line(result)
    # the campaign's workers bind the same drop with the same cost
    result = CliRunner().invoke(main, ["campaign", "--instance", str(drop), "--cost", "report",
                                       "--flights", "2", "--duration", "0.4", "--workers", "1",
                                       "--out", str(tmp_path / "campaign")])
    assert result.exit_code == 0, result.output


def test_a_source_edited_after_its_first_build_is_refused(genuine, tmp_path):
    drop = _copy(genuine, tmp_path / "edited")
    assert quadmpc.load(drop).horizon == 3                 # the cached binding, a hit
    src = next((drop / "src").glob("idirs_f32_axis.c"))
    src.write_text(src.read_text().replace("QMPC", "QMPC", 1) + "\n/* edited */\n")
    _refused(drop, str(drop), "content_hash")
    header = drop / "include" / "idirs_version.h"
    _copy(genuine, drop)
    header.write_text(header.read_text().replace(json.loads(
        (drop / "model.json").read_text())["content_hash"], "0" * 64))
    _refused(drop, "idirs_version.h")


def _mutated(genuine: Path, dst: Path, edit) -> Path:
    drop = _copy(genuine, dst)
    meta = json.loads((drop / "model.json").read_text())
    edit(meta)
    (drop / "model.json").write_text(json.dumps(meta))
    return drop


NAMED_EDITS = {
    "costs-list": (lambda m: m["options"].__setitem__("costs", ["mi"]), "options.costs"),
    "hash-int": (lambda m: m.__setitem__("content_hash", 123), "content_hash"),
    "hash-other": (lambda m: m.__setitem__("content_hash", "a" * 64), "content_hash"),
    "weight-edited": (lambda m: m["options"]["costs"]["idirs"].__setitem__("velocity", 5.0),
                      "options.costs.idirs"),
    "weight-text": (lambda m: m["options"]["costs"]["idirs"].__setitem__("jerk", "1"),
                    "options.costs.idirs"),
    "jerk-floor": (lambda m: m["options"].__setitem__("jerk_floor", 1e-3), "jerk_floor"),
    "horizon": (lambda m: m["options"].__setitem__("horizon", 4), "options.horizon"),
    "dt": (lambda m: m["options"].__setitem__("dt", 0.2), "options.dt"),
    "name": (lambda m: m["options"].__setitem__("name", "Bad Name"), "options.name"),
    "options-missing": (lambda m: m.pop("options"), "options"),
    "top-level-list": (lambda m: (m.clear()), "content_hash"),
    "metadata": (lambda m: m.__setitem__("casadi_version", "0"), "casadi_version"),
    "range": (lambda m: m["instances"]["idirs_f32"]["resolvable_range_per_j_max"]
              .__setitem__("target", 1.0), "resolvable_range_per_j_max"),
}


@pytest.mark.parametrize("name", sorted(NAMED_EDITS))
def test_an_edited_model_json_is_refused_naming_the_field(genuine, tmp_path, name):
    edit, field = NAMED_EDITS[name]
    drop = _mutated(genuine, tmp_path / name, edit)
    _refused(drop, "model.json", field)
    inst = quadmpc.load(genuine)                   # the genuine drop, in the same process
    assert dict(inst.weights) == {"position": 1.0, "velocity": 0.02, "acceleration": 0.0,
                                  "jerk": 2e-4}


JSON_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(),
                        st.text(max_size=6), st.lists(st.integers(), max_size=2),
                        st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
FIELDS = [("content_hash",), ("options",), ("options", "name"), ("options", "horizon"),
          ("options", "dt"), ("options", "max_iter"), ("options", "jerk_floor"),
          ("options", "costs"), ("options", "costs", "idirs"),
          ("options", "costs", "idirs", "position"), ("options", "costs", "idirs", "jerk"),
          ("instances",), ("param_names",), ("quadmpc_version",)]


@settings(max_examples=80, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.sampled_from(FIELDS), value=JSON_VALUES)
def test_any_field_of_model_json_edited_is_refused_or_the_same(genuine, tmp_path, where, value):
    """Any field set to any JSON value: refused in one line naming model.json (DropError),
    or the drop is exactly the genuine one; the genuine drop then loads with its values."""
    genuine_meta = json.loads((genuine / "model.json").read_text())

    def edit(meta):
        node = meta
        for key in where[:-1]:
            node = node[key]
        node[where[-1]] = value

    drop = _mutated(genuine, tmp_path / "any", edit)
    meta = json.loads((drop / "model.json").read_text())
    if _typed(meta) == _typed(genuine_meta):        # the same values (1 for 1.0 too)
        assert quadmpc.load(drop).weights == quadmpc.load(genuine).weights
    else:
        _refused(drop, "model.json")
    assert quadmpc.load(genuine).weights["velocity"] == 0.02


def _typed(value):
    """``value`` with bools told apart from the numbers 0 and 1."""
    if isinstance(value, bool):
        return ("bool", value)
    if isinstance(value, dict):
        return {k: _typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_typed(v) for v in value]
    return value


def _entry(cache: Path) -> Path:
    (entry,) = [p for p in cache.iterdir() if p.name.startswith("_quadmpc_idirs_")]
    return entry


def _whole(entry: Path) -> bool:
    return qi._entry(entry) is not None


@pytest.mark.parametrize("damage", ["truncated", "leftover-file", "empty", "manifest-garbage"])
def test_a_broken_cache_entry_is_rebuilt(genuine, cache, monkeypatch, damage):
    entry = _entry(cache)
    so = entry / json.loads((entry / "entry.json").read_text())["so"]
    if damage == "truncated":            # a new, short file (this process maps the old one)
        short = entry / "short"
        short.write_bytes(so.read_bytes()[:4096])
        os.replace(short, so)
    elif damage == "leftover-file":
        (entry / "idirs.o").write_bytes(b"\0" * 16)
    elif damage == "empty":
        for p in entry.iterdir():
            p.unlink()
    else:
        (entry / "entry.json").write_text("{not json")
    assert not _whole(entry)
    monkeypatch.setattr(qi, "_LOADED", {})           # as a fresh process finds the cache
    inst = quadmpc.load(genuine)
    assert inst.horizon == 3 and _whole(_entry(cache))
    assert sorted(os.listdir(_entry(cache))) == sorted(["entry.json", so.name])


def test_an_unwritable_cache_is_one_line(genuine, tmp_path, monkeypatch):
    monkeypatch.setenv("QUADMPC_CACHE", "/proc/version/cache")
    monkeypatch.setattr(qi, "_LOADED", {})
    with pytest.raises(RuntimeError) as info:
        quadmpc.load(genuine)
    assert "\n" not in str(info.value) and "QUADMPC_CACHE" in str(info.value)


def test_not_a_drop_is_refused_naming_the_file(tmp_path):
    _refused(tmp_path, "model.json")
    (tmp_path / "model.json").write_bytes(b"\xff\xfe")
    _refused(tmp_path, "model.json")
    (tmp_path / "model.json").write_text("[1, 2]")
    _refused(tmp_path, "model.json", "top level")
    result = CliRunner().invoke(main, ["sim", "--instance", str(tmp_path), "--duration", "0.4",
                                       "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--instance" in _one_error_line(result)
