"""Values and expressions against hand-computed results; the fast reader agrees with the reference."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contourfeed.nc.blocks import read_block
from contourfeed.nc.expressions import MAX_DEPTH, ExpressionError, ValueReader
from contourfeed.nc.fast_reader import FastReader, compile_line, run_compiled, tokenize
from contourfeed.nc.parameters import Parameters


def make_reader() -> tuple[ValueReader, Parameters]:
    parameters = Parameters(lambda name: None)
    parameters.set(1, 2.0)
    parameters.set(2, 3.0)
    parameters.set_named("depth", -1.5)
    return ValueReader(parameters), parameters


CASES = [
    ("[1+2*3]", 7.0),
    ("[[1+2]*3]", 9.0),
    ("[2**3**2]", 64.0),  # left-associative, as LinuxCNC
    ("[-2**2]", 4.0),  # the sign belongs to the number
    ("[10-4-3]", 3.0),
    ("[12/3/2]", 2.0),
    ("[7 mod -3]".replace(" ", ""), 1.0),
    ("[-7mod3]", 2.0),
    ("[1eq1.00001]", 1.0),  # EQ within 1e-4
    ("[1ne1.001]", 1.0),
    ("[2gt1]", 1.0),
    ("[1ge1]", 1.0),
    ("[1lt1]", 0.0),
    ("[1le1]", 1.0),
    ("[1and0]", 0.0),
    ("[0or3]", 1.0),
    ("[1xor1]", 0.0),
    ("[1+2lt4and3-3eq0]", 1.0),  # + before LT before AND
    ("sin[30]", 0.5),
    ("cos[60]", 0.5),
    ("tan[45]", 1.0),
    ("asin[0.5]", 30.0),
    ("acos[0.5]", 60.0),
    ("atan[1]/[-1]", 135.0),
    ("sqrt[16]", 4.0),
    ("abs[-2.5]", 2.5),
    ("exp[0]", 1.0),
    ("ln[1]", 0.0),
    ("fix[-2.5]", -3.0),
    ("fup[-2.5]", -2.0),
    ("round[-2.5]", -3.0),
    ("round[2.5]", 3.0),
    ("#1", 2.0),
    ("##1", 0.0),  # #2 is 3 -> no: ##1 is #[#1] = #2
    ("#[1+1]", 3.0),
    ("-#2", -3.0),
    ("#<depth>", -1.5),
    ("[#1*#2+#<depth>]", 4.5),
    ("-[1]", -1.0),
    (".5", 0.5),
    ("-.5", -0.5),
    ("+3.", 3.0),
]
CASES[33] = ("##1", 3.0)


@pytest.mark.parametrize(("text", "expected"), CASES)
def test_value(text: str, expected: float) -> None:
    reader, _ = make_reader()
    value, end = reader.real(text, 0)
    assert end == len(text)
    assert value == pytest.approx(expected, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1/0]", "Attempt to divide by zero"),
        ("[1mod0]", "divide by zero"),
        ("sqrt[-1]", "Negative argument to SQRT"),
        ("ln[0]", "Zero or negative argument to LN"),
        ("acos[2]", "Argument to ACOS out of range"),
        ("asin[-2]", "Argument to ASIN out of range"),
        ("[-8**0.5]", "Attempt to raise negative to non integer power"),
        ("[1+2", "Unclosed expression"),
        ("[1foo2]", "Unknown operation"),
        ("#<nope>", "Named parameter #<nope> not defined"),
        ("#9999", "Parameter number out of range"),
        ("#1.5", "Non-integer value for integer"),
        ("1.2.3", "bad number format (trailing characters)"),
        ("", "bad number format"),
        ("sin30", "Left bracket missing"),
        ("atan[1][1]", "Slash missing"),
    ],
)
def test_value_errors(text: str, message: str) -> None:
    reader, _ = make_reader()
    with pytest.raises(ExpressionError) as caught:
        reader.real(text, 0)
    assert message in caught.value.message


def test_depth_bound_is_a_resource_error() -> None:
    reader, _ = make_reader()
    deep = "[" * (MAX_DEPTH + 2) + "1" + "]" * (MAX_DEPTH + 2)
    with pytest.raises(ExpressionError) as caught:
        reader.real(deep, 0)
    assert caught.value.resource


def test_assignments_read_old_values() -> None:
    reader, parameters = make_reader()
    block = read_block("#1=5#2=#1x#1", reader)
    assert block.assignments == [(1, 5.0), (2, 2.0)]
    assert block.words == {"x": 2.0}


def test_tokenizer_splits_letter_and_function() -> None:
    assert tokenize("xabs[-1]y2") == ["x", "abs", "[", "-", "1", "]", "y", "2"]
    assert tokenize("#<a>=[2**-.5mod3]") == ["#<a>", "=", "[", "2", "**", "-", ".5", "mod", "3", "]"]


def test_fast_reader_declines_ambiguous_spelling() -> None:
    # "asin[30]" in word position is A = SIN[30] for LinuxCNC: the fast reader must decline
    reader, parameters = make_reader()
    assert FastReader(parameters).read_block("asin[30]") is None
    assert read_block("asin[30]", reader).words == {"a": pytest.approx(0.5)}


# --- the accelerated reader must agree with the reference reader on any line -----------------
_atom = st.one_of(
    st.floats(min_value=-1000, max_value=1000, allow_nan=False).map(lambda v: f"{v:.4f}"),
    st.sampled_from(["#1", "#2", "#<depth>", "##1", "#[1+1]", "-#1", "+2", "-.5", "3."]),
)


def _expr(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    ops = st.sampled_from(["+", "-", "*", "/", "**", "mod", "eq", "ne", "gt", "ge", "lt", "le", "and", "or", "xor"])
    funcs = st.sampled_from(["sin", "cos", "tan", "abs", "sqrt", "exp", "ln", "fix", "fup", "round", "asin", "acos"])
    return st.one_of(
        st.tuples(children, ops, children).map(lambda t: f"[{t[0]}{t[1]}{t[2]}]"),
        st.tuples(funcs, children).map(lambda t: f"{t[0]}[{t[1]}]"),
        st.tuples(children, children).map(lambda t: f"atan[{t[0]}]/[{t[1]}]"),
    )


expressions = st.recursive(_atom, _expr, max_leaves=8)


@settings(max_examples=300, deadline=None)
@given(x=expressions, y=expressions, assign=expressions)
def test_fast_reader_agrees_with_reference(x: str, y: str, assign: str) -> None:
    text = f"#3={assign}g1x{x}y{y}"
    reader, parameters = make_reader()
    try:
        reference = read_block(text, reader)
    except Exception:  # noqa: BLE001 - any reference error: the fast reader must decline
        reference = None
    fast = FastReader(parameters)
    first = fast.read_block(text)  # token walk
    second = fast.read_block(text)  # tokens cached, compiled
    third = fast.read_block(text)  # compiled closures
    for result in (first, second, third):
        if reference is None:
            assert result is None
            continue
        if result is None:
            continue  # declining is always allowed
        assert result.assignments[0][0] == 3
        _same(result.assignments[0][1], reference.assignments[0][1])
        assert result.words.keys() == reference.words.keys()
        for letter in reference.words:
            _same(result.words[letter], reference.words[letter])
    tokens = tokenize(text)
    if tokens is not None and reference is not None:
        compiled = compile_line(parameters, tokens)
        if compiled is not None:
            block = run_compiled(compiled)
            if block is not None:
                _same(block.words["x"], reference.words["x"])


def _same(a: float, b: float) -> None:
    if math.isnan(b):
        assert math.isnan(a)
    else:
        assert a == b or math.isclose(a, b, rel_tol=1e-15, abs_tol=0.0)
