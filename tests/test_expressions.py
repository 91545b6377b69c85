"""The KB expression language: values as Python's own operators give them, never eval."""
import pytest

from ernest.errors import ExpressionError
from ernest.expressions import compile_expression

CASES = [
    ("1 and 0 or 5", 5), ("0 or '' or 'x'", "x"), ("2 and 3", 3), ("0 and undefined_name", 0),
    ("1 or undefined_name", 1), ("not 0 and 2", 2), ("1 < 2 < 3", True), ("3 > 2 > 2", False),
    ("2 ** 3 ** 2", 512), ("-2 ** 2", -4), ("7 // 2 + 7 % 2", 4), ("'a' in ['a', 'b']", True),
    ("'c' not in ['a', 'b']", True), ("x.y[1] if x.y else 0", 20), ("max(1, min(5, 3))", 3),
    ("len(unique([3, 1, 3]))", 2), ("distance([0, 0], [3, 4])", 5.0), ("null", None),
]


@pytest.mark.parametrize("source,value", CASES)
def test_values(source, value):
    assert compile_expression(source).evaluate({"x": {"y": [10, 20]}}) == value


@pytest.mark.parametrize("source,column", [("1 +", 4), ("a ** * b", 6), ("f(", 3)])
def test_syntax_errors_have_columns(source, column):
    with pytest.raises(ExpressionError) as exc:
        compile_expression(source)
    assert exc.value.column == column


def test_only_whitelisted_functions():
    with pytest.raises(ExpressionError, match="unknown function 'open'"):
        compile_expression("open('/etc/passwd')")
    with pytest.raises(ExpressionError, match="unknown name"):
        compile_expression("__import__").evaluate({})
