"""Fuzzing the scenario loader: whatever the document, parse_scenario / load_scenario either
succeed or raise one InputError whose one-line message starts with the key path at fault.

Three sources of documents: random structures, the config/ files with one key path mutated, and
random bytes / text written to a file. Any other exception type (TypeError from numpy, RecursionError,
UnicodeDecodeError, ...) fails the test.
"""

from __future__ import annotations

import copy
import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaas_ros.core.errors import GaasError, InputError
from gaas_ros.core.scenario import load_scenario, parse_scenario

from paths import CONFIG

# GAAS_FUZZ_EXAMPLES=5000 for a longer hunt; 250 keeps the default suite at a few seconds.
FUZZ = settings(max_examples=int(os.environ.get("GAAS_FUZZ_EXAMPLES", "250")), deadline=None,
                suppress_health_check=[HealthCheck.too_slow])

CONFIGS = {name: yaml.safe_load((CONFIG / name).read_text())
           for name in ("case_study_1.yaml", "case_study_2.yaml", "case_study_1_synthesis.yaml")}

TOP_KEYS = ("name", "description", "concrete", "abstract", "epsilon", "input_bound", "abstract_bounds", "budget",
            "input_form", "certificate", "synthesis", "controller", "initial", "simulation")
NESTED_KEYS = ("A", "B", "C", "M", "K", "a1", "P", "Q", "R", "S", "x", "xhat", "uhat", "t0", "type", "gains",
               "thresholds", "component", "knots", "t", "u", "slope", "until", "duration", "mode", "step",
               "output_step", "saturate", "objective", "rate", "a1_range", "a1_grid", "a1_refine", "solver",
               "xhat_max", "uhat_max", "rbar_max", "drift_fraction")
# A message names its key path first; these are the roots it may start with (plus the document's own keys).
ROOTS = set(TOP_KEYS) | {"scenario", "certificate / synthesis"}

# --- strategies --------------------------------------------------------------------------------

NASTY_STRINGS = st.sampled_from(["1+2j", "(1+2j)", "2j", "1e-3", "nan", ".inf", "-.inf", "inf", "", " ", "0x10",
                                 "1_000", "true", "null", "~", "[1, 2]", "{a: 1}", "A", "M", "\n", "é", "\x00"])
NASTY_NUMBERS = st.sampled_from([math.nan, math.inf, -math.inf, 10 ** 400, -(10 ** 400), 2 ** 64, 1e308, -1e308,
                                 5e-324, 0, -0.0, 1 + 2j, 2j, complex(math.nan, 0)])
SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=-(10 ** 500), max_value=10 ** 500),
    st.floats(allow_nan=True, allow_infinity=True), st.complex_numbers(), st.text(max_size=8), NASTY_STRINGS,
    NASTY_NUMBERS, st.binary(max_size=4), st.dates(),
)
KEYS = st.one_of(st.sampled_from(TOP_KEYS + NESTED_KEYS), st.text(max_size=6), st.integers(-3, 3), st.none(),
                 st.booleans())
JUNK = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                     st.dictionaries(KEYS, inner, max_size=4)), max_leaves=12)
NON_NUMBERS = st.one_of(st.none(), st.booleans(), st.text(max_size=6), NASTY_STRINGS, st.complex_numbers(),
                        st.sampled_from([math.nan, math.inf, -math.inf, 10 ** 400, -(10 ** 400), 1 + 2j]),
                        st.dictionaries(st.text(max_size=3), st.integers(), max_size=2), st.binary(max_size=3))


def matrices(max_dim: int = 3) -> st.SearchStrategy:
    """Well-formed and ill-formed matrices: random shapes, ragged rows, scalars, 3-D nesting, junk entries."""
    entry = st.one_of(st.floats(-10, 10), st.integers(-3, 3), SCALARS)
    good = st.integers(0, max_dim).flatmap(lambda r: st.integers(0, max_dim).flatmap(
        lambda c: st.lists(st.lists(st.floats(-10, 10), min_size=c, max_size=c), min_size=r, max_size=r)))
    ragged = st.lists(st.lists(entry, max_size=max_dim), max_size=max_dim)
    deep = st.lists(st.lists(st.lists(entry, max_size=2), max_size=2), max_size=2)
    return st.one_of(good, good, ragged, deep, entry, st.lists(entry, max_size=max_dim))


@st.composite
def structured_documents(draw) -> dict:
    """Scenario-shaped documents with consistent dimensions, then (mostly) one field made wrong: these get
    past the first checks, to the certificate, the controller and the initial state."""
    n, p = draw(st.integers(1, 3), label="n"), draw(st.integers(1, 2), label="p")
    m, nr = draw(st.integers(1, n), label="m"), draw(st.integers(1, n), label="nr")
    mr = draw(st.integers(1, min(m, nr)), label="mr")
    entry = st.floats(-3, 3, allow_subnormal=False)

    def mat(r: int, c: int) -> list:
        return draw(st.lists(st.lists(entry, min_size=c, max_size=c), min_size=r, max_size=r))

    cert = {"M": mat(n, n), "K": mat(m, n), "a1": draw(st.floats(0.01, 5))}
    if draw(st.booleans(), label="P, Q, R, S given"):
        cert.update(P=mat(n, nr), Q=mat(m, nr), R=mat(m, mr), S=mat(n, mr))
    controller = draw(st.sampled_from([
        {"type": "constant", "u": mat(1, mr)[0]},
        {"type": "ramp", "slope": 0.1, "until": 2.0},
        {"type": "profile", "knots": [{"t": 0.0, "u": mat(1, mr)[0]}, {"t": 1.0, "u": mat(1, mr)[0]}]},
        {"type": "piecewise_gain", "thresholds": [0.0, 1.0], "gains": [mat(mr, nr) for _ in range(3)]},
    ]), label="controller")
    doc = {"concrete": {"A": mat(n, n), "B": mat(n, m), "C": mat(p, n)},
           "abstract": {"A": mat(nr, nr), "B": mat(nr, mr), "C": mat(p, nr)},
           "epsilon": draw(st.floats(0.01, 2)), "input_bound": draw(st.floats(0.01, 2)), "certificate": cert,
           "controller": controller, "initial": {"x": mat(1, n)[0], "xhat": mat(1, nr)[0]},
           "simulation": {"duration": 1.0, "mode": "sampled", "step": 0.1}}
    if draw(st.integers(0, 4), label="fault?"):
        path = draw(st.sampled_from(key_paths(doc)), label="path")
        _set(doc, path, draw(st.one_of(matrices(), JUNK, NON_NUMBERS), label="value"))
    return doc


def key_paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a document: ('certificate', 'M', 0, 1) for certificate.M[0][1]."""
    out = [prefix] if prefix else []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for k, v in items:
        out += key_paths(v, prefix + (k,))
    return out


def dotted(path: tuple) -> str:
    """The loader's spelling of a key path: controller.knots[0].t."""
    s = ""
    for k in path:
        s += f"[{k}]" if isinstance(k, int) else (f".{k}" if s else str(k))
    return s


def leaf_paths(data: Any, want) -> list[tuple]:
    return [p for p in key_paths(data) if want(_at(data, p))]


def _at(data: Any, path: tuple) -> Any:
    for k in path:
        data = data[k]
    return data


def _set(data: Any, path: tuple, value: Any) -> None:
    _at(data, path[:-1])[path[-1]] = value


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# --- the property ------------------------------------------------------------------------------

def parse_or_input_error(data: Any) -> InputError | None:
    """Parse `data`; return None on success, the InputError otherwise. Anything else propagates."""
    try:
        parse_scenario(data)
    except InputError as exc:
        assert isinstance(exc, GaasError)
        check_message(str(exc), data)
        return exc
    return None


def check_message(msg: str, data: Any) -> None:
    assert msg and "\n" not in msg, f"not one line: {msg!r}"
    roots = ROOTS | ({f(str(k)) for k in data for f in (str, repr)} if isinstance(data, dict) else set())
    assert any(msg.startswith(r) and msg[len(r):len(r) + 1] in (":", ".", "[", " ") for r in roots), \
        f"the message does not start with a key path: {msg!r}"
    assert "Traceback" not in msg


@FUZZ
@given(st.one_of(JUNK, st.dictionaries(st.one_of(st.sampled_from(TOP_KEYS), KEYS), JUNK, max_size=6)))
@pytest.mark.slow
def test_random_structures_give_only_input_errors(data):
    parse_or_input_error(data)


@FUZZ
@given(structured_documents())
@pytest.mark.slow
def test_random_scenario_shaped_documents_give_only_input_errors(data):
    parse_or_input_error(data)


@FUZZ
@given(st.sampled_from(sorted(CONFIGS)), st.data())
def test_one_mutated_key_path_gives_only_input_errors(name, draw):
    data = copy.deepcopy(CONFIGS[name])
    path = draw.draw(st.sampled_from(key_paths(data)), label="path")
    op = draw.draw(st.sampled_from(["replace", "replace", "delete", "unknown_key", "wrap", "stringify"]), label="op")
    if op == "replace":
        _set(data, path, draw.draw(st.one_of(JUNK, matrices()), label="value"))
    elif op == "delete":
        parent = _at(data, path[:-1])
        del parent[path[-1]]
    elif op == "unknown_key":
        target = _at(data, path)
        if not isinstance(target, dict):
            target = data
        target[draw.draw(st.text(min_size=1, max_size=6).filter(lambda k: k not in target), label="key")] = 1
    elif op == "wrap":
        _set(data, path, [_at(data, path)])
    else:
        _set(data, path, str(_at(data, path)))
    parse_or_input_error(data)


@FUZZ
@given(st.sampled_from(sorted(CONFIGS)), st.data())
def test_a_bad_number_is_reported_at_its_exact_key_path(name, draw):
    """Replace one numeric leaf (a matrix entry, ε, a1, t0, ...) by a non-number: the message starts there."""
    data = copy.deepcopy(CONFIGS[name])
    path = draw.draw(st.sampled_from(leaf_paths(data, _is_number)), label="path")
    _set(data, path, draw.draw(NON_NUMBERS, label="value"))
    exc = parse_or_input_error(data)
    assert exc is not None, f"{dotted(path)} = {_at(data, path)!r} was accepted"
    assert str(exc).startswith(dotted(path) + ": "), str(exc)


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_config_files_parse(name):
    assert parse_or_input_error(copy.deepcopy(CONFIGS[name])) is None


# --- files: bytes and text ---------------------------------------------------------------------

YAML_SNIPPETS = st.sampled_from([
    "a: &x [*x]\n", "concrete: {A: &x [*x], B: [[1]], C: [[1]]}\n", "[" * 2000, "{" * 2000, "- " * 2000 + "1\n",
    "? [1, 2]\n: 3\n", "!!python/object:os.system {}\n", "epsilon: !!float nan\n", "epsilon: 1e-3\n",
    "epsilon: 1.0e+400\n", "\t- 1\n", "a: 1\na: 2\n", "--- 1\n--- 2\n", "%YAML 1.1\n---\na: 1\n", "&a\n", "*a\n",
    "epsilon: !!binary aGVsbG8=\n", "epsilon: !!set {1, 2}\n", "epsilon: 2001-12-14\n", "key: 'unclosed\n",
    "concrete:\n  A: [[0, 1], [0, 0]\n", "\ufeffname: x\n", "\x00\x01", "",
])


def _load_text(text: str | bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
        try:
            load_scenario(path)
        except InputError as exc:
            msg = str(exc)
            assert "\n" not in msg, f"not one line: {msg!r}"
            assert msg.startswith(f"{path}: "), msg


@FUZZ
@given(st.binary(max_size=200))
def test_random_bytes_give_only_input_errors(raw):
    _load_text(raw)


@FUZZ
@given(st.one_of(st.text(max_size=200), YAML_SNIPPETS,
                 st.builds(lambda d, cut: yaml.safe_dump(d)[:cut], st.sampled_from(list(CONFIGS.values())),
                           st.integers(0, 2000)),
                 st.builds(lambda a, b: a + b, YAML_SNIPPETS, st.text(max_size=40))))
@pytest.mark.slow
def test_random_text_gives_only_input_errors(text):
    _load_text(text)


@pytest.mark.parametrize("text", [
    "a: &x [*x]\n", "[" * 5000,
    "concrete: {A: &x [*x], B: [[1]], C: [[1]]}\nabstract: {A: [[0]], B: [[1]], C: [[1]]}\n",
], ids=["alias-loop", "5000-brackets", "alias-loop-in-a-matrix"])
def test_recursive_and_deeply_nested_yaml(text):
    _load_text(text)


# --- what the fuzzing found, pinned ------------------------------------------------------------

def _cs1() -> dict:
    return copy.deepcopy(CONFIGS["case_study_1.yaml"])


def _syn() -> dict:
    return copy.deepcopy(CONFIGS["case_study_1_synthesis.yaml"])


def _ragged_gain(d: dict) -> None:
    d["abstract"] = {"A": [[0, 0], [0, 0]], "B": [[1], [0]], "C": [[1, 0]]}
    d["initial"] = {"x": [0.0, 0.0], "xhat": [0.0, 0.0]}
    d["certificate"].update(P=[[1, 0], [0, 1]], Q=[[0, 0]], R=[[0]], S=[[0], [0]])
    d["controller"].update(gains=[[[1, 0]], [[1, 0]], [[1, 0]], [[], [1]]])


@pytest.mark.parametrize("base, edit, message", [
    (_cs1, lambda d: d["concrete"]["C"][0].__setitem__(0, -(2 ** 63) - 1), None),   # beyond int64: np.isfinite
    #                                                  raised TypeError; it is a float, so it is accepted now
    (_cs1, lambda d: d.update(epsilon=10 ** 400), r"epsilon: expected a finite number, got an integer beyond"),
    (_syn, lambda d: d["synthesis"].update(a1_range=[[1], [2]]),              # TypeError in the range check
     r"synthesis\.a1_range\[0\]: expected a number, got a list"),
    (_cs1, lambda d: d["abstract"]["B"].pop(0),                               # B = []: a 1x0 matrix
     r"abstract\.B: expected at least one input \(column\), got an empty matrix"),
    (_cs1, lambda d: d["concrete"].update(C=[[]]), r"concrete\.C: expected shape \?x2, got 1x0"),
    (_cs1, _ragged_gain, r"controller\.gains\[3\]: expected a matrix of numbers"),   # np.ndim on a ragged list
    (_cs1, lambda d: d["concrete"].update(C=[[0, 0]]),                        # message without its key path
     r"abstract\.C: C P = Ĉ has no solution"),
    (_cs1, lambda d: d["concrete"].update(A=[[[0, 1], [0, 0]]]), r"concrete\.A\[0\]\[0\]: expected a number, got a list"),
    (_cs1, lambda d: d["certificate"].update(a1=1 + 2j), r"certificate\.a1: expected a real number, got the complex"),
    (_cs1, lambda d: d["certificate"]["M"][1].__setitem__(0, "(1+2j)"),
     r"certificate\.M\[1\]\[0\]: expected a real number, got the complex value '\(1\+2j\)'"),
    (_cs1, lambda d: d["controller"].update({"bad\nkey": 1}), r"^controller\.'bad\\nkey': unknown key"),
    (_cs1, lambda d: d.update(name="x" * 500), None),                          # long values are fine ...
    (_cs1, lambda d: d.update(description=["x" * 500] * 50), r"^description: expected a string, got list \['x"),
], ids=["int-beyond-int64", "int-beyond-float", "nested-a1_range", "B-without-columns", "C-without-columns",
        "ragged-gain", "C-P-unsolvable", "3-D-matrix", "complex-a1", "complex-text", "odd-unknown-key",
        "long-name", "long-value-in-message"])
def test_found_by_fuzzing(base, edit, message):
    data = base()
    edit(data)
    exc = parse_or_input_error(data)
    if message is None:
        assert exc is None
    else:
        assert exc is not None and re.search(message, str(exc)), exc
        assert len(str(exc)) < 300, str(exc)                                     # ... and messages stay short


@pytest.mark.parametrize("raw, message", [
    (b"\xff\xfename: x\n", r"not UTF-8 text \(byte 0: invalid start byte\)"),
    (b"[" * 5000, r"not valid YAML \("),
    (b"concrete: {A: &x [*x], B: [[1]], C: [[1]]}\n", r"concrete\.A\[0\]\[0\]: expected a number, got a list"),
    (b"epsilon: !!float nan\n 0", r"not valid YAML \(line 1, column 10: tag:yaml.org,2002:float 'nan 0': could not "
                                   r"convert string to float"),      # ValueError from inside PyYAML (CI, session 9)
    (b"epsilon: !!int x\n", r"not valid YAML \(line 1, column 10: tag:yaml.org,2002:int 'x': invalid literal"),
    (b"epsilon: !!binary 'not base64!'\n", r"not valid YAML \(line 1, column 10: failed to decode base64"),
], ids=["not-utf8", "5000-brackets", "alias-loop-in-a-matrix", "tagged-float", "tagged-int", "tagged-binary"])
def test_files_found_by_fuzzing(tmp_path, raw, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(raw)
    with pytest.raises(InputError, match=message):
        load_scenario(path)
