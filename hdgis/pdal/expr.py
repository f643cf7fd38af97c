"""PDAL expressions, assignment expressions and dimension ranges, on numpy arrays.

PDAL's expression language (``Classification == 2 && Z > 10``), the assignment
form of ``filters.assign`` (``Classification = 0 WHERE Z < 1``) and its older
range form (``Classification[1:1]=2``) are parsed once, when the pipeline is
validated, into small trees that are then evaluated vectorised over a cloud.
Nothing is ever passed to :func:`eval`.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hdgis.errors import PipelineError

_TOKEN = re.compile(r"""
    \s*(?:
      (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
    | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
    | (?P<op>==|!=|>=|<=|&&|\|\||[-+*/()<>!])
    )""", re.VERBOSE)

Getter = Callable[[str], np.ndarray]


@dataclass(frozen=True)
class Expression:
    """A parsed PDAL expression; call :meth:`evaluate` with a dimension getter."""

    text: str
    tree: tuple

    @property
    def dimensions(self) -> set[str]:
        """Every dimension name the expression reads."""
        found: set[str] = set()

        def walk(node: tuple) -> None:
            if node[0] == "dim":
                found.add(node[1])
            for child in node[1:]:
                if isinstance(child, tuple):
                    walk(child)
        walk(self.tree)
        return found

    def evaluate(self, get: Getter, size: int) -> np.ndarray:
        """Evaluate over ``size`` points; ``get(name)`` returns a dimension's values."""
        value = _evaluate(self.tree, get)
        return np.broadcast_to(np.asarray(value), (size,))


def parse_expression(text: str, where: str = "expression") -> Expression:
    """Parse a PDAL expression (arithmetic, comparisons, ``&&``, ``||``, ``!``).

    >>> e = parse_expression("Classification == 2 && Z > 1.5")
    >>> sorted(e.dimensions)
    ['Classification', 'Z']
    """
    tokens = _tokenize(text, where)
    parser = _Parser(tokens, text, where)
    tree = parser.parse_or()
    if parser.position != len(tokens):
        raise PipelineError(f"{where}: unexpected {tokens[parser.position][1]!r} in {text!r}")
    return Expression(text, tree)


def _tokenize(text: str, where: str) -> list[tuple[str, str]]:
    tokens: list[tuple[str, str]] = []
    position = 0
    text = text.rstrip()
    while position < len(text):
        match = _TOKEN.match(text, position)
        if not match or match.end() == position:
            raise PipelineError(f"{where}: cannot parse {text[position:]!r} in {text!r}")
        kind = match.lastgroup
        tokens.append((kind, match.group(kind)))
        position = match.end()
    if not tokens:
        raise PipelineError(f"{where}: empty expression")
    return tokens


class _Parser:
    """Recursive descent, loosest binding first: || && comparison + * unary."""

    def __init__(self, tokens: list[tuple[str, str]], text: str, where: str) -> None:
        self.tokens, self.text, self.where, self.position = tokens, text, where, 0

    def _peek(self) -> str | None:
        return self.tokens[self.position][1] if self.position < len(self.tokens) else None

    def _take(self) -> tuple[str, str]:
        if self.position >= len(self.tokens):
            raise PipelineError(f"{self.where}: expression {self.text!r} ends too early")
        token = self.tokens[self.position]
        self.position += 1
        return token

    def _binary(self, operators: tuple[str, ...], operand: Callable[[], tuple]) -> tuple:
        node = operand()
        while self._peek() in operators:
            op = self._take()[1]
            node = ("op", op, node, operand())
        return node

    def parse_or(self) -> tuple:
        return self._binary(("||",), self.parse_and)

    def parse_and(self) -> tuple:
        return self._binary(("&&",), self.parse_compare)

    def parse_compare(self) -> tuple:
        return self._binary(("==", "!=", ">", ">=", "<", "<="), self.parse_sum)

    def parse_sum(self) -> tuple:
        return self._binary(("+", "-"), self.parse_product)

    def parse_product(self) -> tuple:
        return self._binary(("*", "/"), self.parse_unary)

    def parse_unary(self) -> tuple:
        if self._peek() in ("-", "!", "+"):
            op = self._take()[1]
            return ("unary", op, self.parse_unary())
        return self.parse_primary()

    def parse_primary(self) -> tuple:
        kind, value = self._take()
        if kind == "number":
            return ("num", float(value))
        if kind == "name":
            return ("dim", value)
        if value == "(":
            node = self.parse_or()
            if self._take()[1] != ")":
                raise PipelineError(f"{self.where}: missing ')' in {self.text!r}")
            return node
        raise PipelineError(f"{self.where}: unexpected {value!r} in {self.text!r}")


_OPS = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide,
    "==": np.equal, "!=": np.not_equal, ">": np.greater, ">=": np.greater_equal,
    "<": np.less, "<=": np.less_equal, "&&": np.logical_and, "||": np.logical_or,
}


def _evaluate(node: tuple, get: Getter):
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "dim":
        return np.asarray(get(node[1]), dtype=np.float64)
    if kind == "unary":
        value = _evaluate(node[2], get)
        if node[1] == "!":
            return np.logical_not(value)
        return -value if node[1] == "-" else value
    with np.errstate(divide="ignore", invalid="ignore"):
        return _OPS[node[1]](_evaluate(node[2], get), _evaluate(node[3], get))


# --- assignment expressions -------------------------------------------------

@dataclass(frozen=True)
class Assignment:
    """``Dimension = value [WHERE condition]`` (or a range-conditioned constant)."""

    dimension: str
    value: Expression
    condition: Expression | DimRange | None = None


_ASSIGN = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=(?!=)(.*)$", re.DOTALL)
_WHERE = re.compile(r"\bWHERE\b", re.IGNORECASE)


def parse_assignment(text: str, where: str = "filters.assign value") -> Assignment:
    """Parse ``"Dim = expression [WHERE condition]"``.

    >>> a = parse_assignment("Classification = 2 WHERE Z < 1")
    >>> a.dimension, a.value.text, a.condition.text
    ('Classification', '2', 'Z < 1')
    """
    match = _ASSIGN.match(text)
    if not match:
        raise PipelineError(f"{where}: expected 'Dimension = expression [WHERE condition]', got {text!r}")
    dimension, rest = match.group(1), match.group(2)
    parts = _WHERE.split(rest, maxsplit=1)
    value = parse_expression(parts[0].strip(), where)
    condition = parse_expression(parts[1].strip(), where) if len(parts) > 1 else None
    return Assignment(dimension, value, condition)


# --- ranges -----------------------------------------------------------------

@dataclass(frozen=True)
class DimRange:
    """A PDAL range such as ``Classification[2:2]``, ``Z(0:]`` or ``Intensity![:100]``."""

    text: str
    dimension: str
    low: float
    high: float
    low_inclusive: bool = True
    high_inclusive: bool = True
    negate: bool = False

    def passes(self, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=np.float64)
        low = values >= self.low if self.low_inclusive else values > self.low
        high = values <= self.high if self.high_inclusive else values < self.high
        inside = low & high
        return ~inside if self.negate else inside

    @property
    def dimensions(self) -> set[str]:
        return {self.dimension}

    def evaluate(self, get: Getter, size: int) -> np.ndarray:
        return np.broadcast_to(self.passes(get(self.dimension)), (size,))


_RANGE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(!?)\s*([\[(])([^:\])]*)(?::([^\])]*))?([\])])\s*$")


def parse_range(text: str, where: str = "range") -> DimRange:
    """Parse a PDAL dimension range.

    >>> r = parse_range("Classification[2:2]")
    >>> r.passes(np.array([1, 2, 3])).tolist()
    [False, True, False]
    >>> parse_range("Z(0:]").passes(np.array([0.0, 0.5])).tolist()
    [False, True]
    """
    match = _RANGE.match(text)
    if not match:
        raise PipelineError(f"{where}: expected a range like 'Classification[2:2]', got {text!r}")
    name, bang, opening, low_text, high_text, closing = match.groups()
    if high_text is None:  # "Name[5]" is the single value 5
        high_text = low_text
    try:
        low = float(low_text) if low_text.strip() else -np.inf
        high = float(high_text) if high_text.strip() else np.inf
    except ValueError:
        raise PipelineError(f"{where}: range bounds must be numbers in {text!r}") from None
    if low > high:
        raise PipelineError(f"{where}: lower bound above upper bound in {text!r}")
    return DimRange(text, name, low, high, opening == "[", closing == "]", bang == "!")


def parse_old_assignment(text: str, where: str = "filters.assign assignment") -> Assignment:
    """Parse the deprecated ``"Classification[1:1]=2"`` form (range, then value)."""
    range_text, sep, value_text = text.rpartition("=")
    if not sep:
        raise PipelineError(f"{where}: expected 'Dimension[low:high]=value', got {text!r}")
    dim_range = parse_range(range_text, where)
    return Assignment(dim_range.dimension, parse_expression(value_text.strip(), where), dim_range)
