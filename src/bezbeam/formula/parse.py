"""Parsing a formula: a tokenizer read as the parser asks, and recursive descent, one
method per precedence level, bounded in length and nesting."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass

from .. import vocabulary as V
from ..errors import FormulaError
from .evaluate import Formula, culprit
from .tree import CONSTANTS, Bin, Call, Node, Num, T, binary, call, neg, num, one_line, render, where

# -- parsing ----------------------------------------------------------------------------
_TOKEN = re.compile(
    r"(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|<=|>=|==|!=|[-+*/(),<>]))"
)
_NAMES = (V.FORMULA_VARIABLE, *V.FORMULA_CONSTANTS)
_USAGE = {"arctan2": "arctan2(y, x)", "min": "min(a, b)", "max": "max(a, b)", "where": "where(cond, a, b)"}
_HINT = f"use {', '.join(_NAMES)} and {', '.join(V.FORMULA_FUNCTIONS)}"


@dataclass
class _Token:
    kind: str  # "num", "name", "op" or "end"
    text: str
    column: int  # from 1


def _tokens(text: str) -> Iterator[_Token]:
    """The tokens of ``text``, read as the parser asks for them (so the first error
    from the left is the one reported), then an ``end`` token."""
    pos, n = 0, len(text)
    while True:
        while pos < n and text[pos].isspace():
            pos += 1
        if pos == n:
            break
        match = _TOKEN.match(text, pos)
        if match is None or match.lastgroup is None:
            char = text[pos]
            why = {
                ".": "attribute access is not allowed",
                "[": "indexing is not allowed",
                "'": "strings are not allowed",
                '"': "strings are not allowed",
                "^": "write a power as **",
                "=": "compare with < <= > >= in the condition of where(cond, a, b)",
            }.get(char, "not part of a formula")
            raise FormulaError(
                f"unexpected character {char!r} in {one_line(text)!r} (column {pos + 1}): {why}",
                pos + 1,
                char,
            )
        yield _Token(match.lastgroup, match.group(), pos + 1)
        pos = match.end()
    yield _Token("end", "", n + 1)


_TOO_DEEP = f"nested too deeply (at most {V.FORMULA_MAX_DEPTH} levels)"


class _Parser:
    """Recursive descent, one method per precedence level; ``depth`` bounds the nesting
    of the calls and :attr:`Node.height` that of the tree."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.stream = _tokens(text)
        self.next: _Token | FormulaError = next(self.stream)
        self.depth = 0

    def peek(self) -> _Token:
        if isinstance(self.next, FormulaError):
            raise self.next
        return self.next

    def peek_text(self) -> str:
        """The next token's text, ``""`` if it is not a token (its error comes later)."""
        return self.next.text if isinstance(self.next, _Token) else ""

    def take(self) -> _Token:
        token = self.peek()
        if token.kind != "end":
            try:
                self.next = next(self.stream)
            except FormulaError as exc:  # reported when the parser gets there
                self.next = exc
        return token

    def error(self, what: str, token: _Token, why: str = "", extra: str = "") -> FormulaError:
        """``WHAT in 'TEXT' (column N): WHY``."""
        tail = f": {why}" if why else ""
        message = f"{what} in {one_line(self.text)!r} (column {token.column}{extra}){tail}"
        return FormulaError(message, token.column, token.text)

    def unexpected(self, token: _Token, expected: str) -> FormulaError:
        if token.kind == "end":
            return self.error("unexpected end", token, f"expected {expected}")
        if token.text in V.FORMULA_COMPARISONS:
            return self.error(
                f"comparison {token.text!r}", token, "allowed only as the condition of where(cond, a, b)"
            )
        if token.text in ("==", "!="):
            return self.error(
                f"{token.text!r}",
                token,
                "not allowed; compare with < <= > >= in the condition of where(cond, a, b)",
            )
        if token.text == ")":
            return self.error("unbalanced ')'", token, "no '(' to close")
        return self.error(f"unexpected {token.text!r}", token, f"expected {expected}")

    def checked(self, node: Node, token: _Token) -> Node:
        if node.height > V.FORMULA_MAX_DEPTH:
            raise self.error("formula", token, _TOO_DEEP)
        return node

    def constant_ok(self, node: Node, token: _Token) -> Node:
        """A constant part that cannot be folded is undefined: an error at parse."""
        parts = (node.a, node.b) if isinstance(node, Bin) else node.args if isinstance(node, Call) else ()
        if parts and all(isinstance(p, Num) for p in parts):
            _, why = culprit(node, 0.0)
            raise self.error(repr(render(node)), token, f"undefined ({why})")
        return self.checked(node, token)

    # the grammar, loosest first
    def formula(self) -> Node:
        node = self.sum()
        token = self.peek()
        if token.kind != "end":
            raise self.unexpected(token, "an operator")
        return node

    def sum(self) -> Node:
        node = self.product()
        while self.peek().text in ("+", "-"):
            token = self.take()
            node = self.constant_ok(binary(token.text, node, self.product()), token)
        return node

    def product(self) -> Node:
        node = self.unary()
        while self.peek().text in ("*", "/"):
            token = self.take()
            node = self.constant_ok(binary(token.text, node, self.unary()), token)
        return node

    def unary(self) -> Node:
        token = self.peek()
        self.depth += 1
        if self.depth > V.FORMULA_MAX_DEPTH:
            raise self.error("formula", token, _TOO_DEEP)
        try:
            if token.text in ("-", "+"):
                self.take()
                operand = self.unary()
                return self.checked(neg(operand), token) if token.text == "-" else operand
            return self.power()
        finally:
            self.depth -= 1

    def power(self) -> Node:
        base = self.atom()
        token = self.peek()
        if token.text != "**":
            return base
        self.take()
        return self.constant_ok(binary("**", base, self.unary()), token)

    def atom(self) -> Node:
        token = self.take()
        if token.kind == "num":
            value = float(token.text)
            if not math.isfinite(value):
                raise self.error(f"number {token.text}", token, "too large for a float")
            return num(value)
        if token.text == "(":
            node = self.sum()
            close = self.peek()
            if close.kind == "end":
                raise self.error("unbalanced '('", token, "no ')' closes it")
            if close.text != ")":
                raise self.unexpected(close, "')'")
            self.take()
            return node
        if token.kind != "name":
            raise self.unexpected(token, "a number, t, a name or '('")
        name = token.text
        if self.peek_text() == "(":
            return self.call(token)
        if name == V.FORMULA_VARIABLE:
            return T
        if name in V.FORMULA_CONSTANTS:
            return Num(CONSTANTS[name])
        if name in V.FORMULA_FUNCTIONS:
            raise self.error(
                f"function {name!r} without arguments", token, f"write {_USAGE.get(name, name + '(x)')}"
            )
        raise self.unknown(token)

    def unknown(self, token: _Token, kind: str = "name") -> FormulaError:
        import difflib  # only for a message

        names = (*_NAMES, *V.FORMULA_FUNCTIONS)
        close = [n for n in names if n == token.text.lower()] or difflib.get_close_matches(
            token.text, names, n=1, cutoff=0.6
        )
        hint = f", did you mean {close[0]!r}?" if close else ""
        err = self.error(f"unknown {kind} {token.text!r}", token, extra=hint)
        return FormulaError(f"{err}; {_HINT}", err.column, err.name)

    def call(self, token: _Token) -> Node:
        name = token.text
        if name not in V.FORMULA_FUNCTIONS:
            if name in _NAMES:
                raise self.error(
                    f"{name!r} followed by '('", token, f"{name} is not a function (write * to multiply)"
                )
            raise self.unknown(token, "function")
        opening = self.take()
        args: list[Node] = []
        cond: tuple[str, Node, Node] | None = None
        if self.peek().text != ")":
            while True:
                if name == "where" and cond is None:
                    cond = self.condition()
                else:
                    args.append(self.sum())
                if self.peek().text != ",":
                    break
                self.take()
        close = self.peek()
        if close.kind == "end":
            raise self.error("unbalanced '('", opening, "no ')' closes it")
        if close.text != ")":
            raise self.unexpected(close, "',' or ')'")
        self.take()
        count = len(args) + (cond is not None)
        arity = V.FORMULA_FUNCTIONS[name]
        if count != arity:
            usage = _USAGE.get(name, f"{name}(x)")
            plural = "s" if arity != 1 else ""
            raise self.error(
                f"{name} with {count} argument{'s' if count != 1 else ''}",
                token,
                f"{usage} takes {arity} argument{plural}",
            )
        if name == "where":
            assert cond is not None
            return self.checked(where(cond[0], cond[1], cond[2], args[0], args[1]), token)
        return self.constant_ok(call(name, *args), token)

    def condition(self) -> tuple[str, Node, Node]:
        lhs = self.sum()
        token = self.peek()
        if token.text not in V.FORMULA_COMPARISONS:
            if token.text in ("==", "!="):
                raise self.unexpected(token, "")
            raise self.error(
                "condition of where", token, "must be a comparison (< <= > >=) of two expressions"
            )
        self.take()
        rhs = self.sum()
        if self.peek().text in V.FORMULA_COMPARISONS:
            raise self.error(
                f"second comparison {self.peek().text!r}",
                self.peek(),
                "one comparison per condition (no chains like a < t < b)",
            )
        return token.text, lhs, rhs


def parse_formula(text: str) -> Formula:
    """Parse ``text`` (a formula in ``t``) once into a :class:`Formula`.

    Raises :class:`~bezbeam.errors.FormulaError` naming the offending token or name and
    its column: an unknown name, a character that is not part of a formula (``.``,
    ``[``, quotes), a comparison outside ``where``, a wrong number of arguments,
    unbalanced parentheses, an empty formula, one too long or nested too deeply, a
    constant part that is undefined (``1/0``).
    """
    if not isinstance(text, str):
        raise FormulaError(f"a formula must be a string, got {type(text).__name__}")
    if len(text) > V.FORMULA_MAX_LENGTH:
        raise FormulaError(
            f"formula too long ({len(text)} characters, at most {V.FORMULA_MAX_LENGTH})",
            V.FORMULA_MAX_LENGTH + 1,
        )
    if not text.strip():
        raise FormulaError("empty formula: write an expression in t, e.g. 'sin(2*pi*t)'", 1)
    return Formula(_Parser(text).formula(), text.strip())
