"""Array layouts and constants that a C kernel shares with its plain-float twin and its ctypes binding,
declared once, in Python, and written into the kernel's header.

Each C twin has a ``layout.py`` beside its sources that describes, as a :class:`Header`, the constants
(tolerances, codes) and the layout of every array its functions take, field by field; the plain-float
code reads the tolerances from it, the binding sizes and packs its arrays by it, and the C reads the
same numbers from the header written from it, ``layout.h``, committed beside the ``.c`` so that any C
build compiles the sources as they are (``tests/test_native_headers.py`` fails when a header is not what
its layout writes; ``python -m cdpr.native.layout`` writes every one again). The functions' C
declarations are the C's own, in a header beside it that includes ``layout.h``.

A field's size is a number of doubles: a constant, a count (``"n"``: one per cable), ``(k, "count")``,
``k`` per count, or a sum of those as ``{"": constant, "count": k, ...}``; the last field of a layout
may be open-ended (``None``). The header
defines per layout and field ``<PREFIX>_<LAYOUT>_<FIELD>``, the field's offset, and
``<PREFIX>_<LAYOUT>_SIZE``; an offset that depends on counts is a macro of exactly those counts, e.g.
``CDPR_POINT_MASS_STEP_INPUTS_H(n)``.
"""
import importlib
import textwrap
from pathlib import Path
from types import ModuleType
from typing import NamedTuple

FILE = "layout.h"            # the header's name, beside its layout.py

Terms = dict[str, int]       # {count: doubles per count, "": constant doubles}
# a field's size as :func:`layout` takes it: constant, count, (k, count), terms, or None (open-ended)
SizeSpec = int | str | tuple[int, str] | Terms | None


class Field(NamedTuple):
    name: str
    size: Terms | None       # None: open-ended


Layout = tuple[Field, ...]


class Header(NamedTuple):
    """A twin's ``layout.h``: the macros' ``prefix`` (``CDPR_POINT_MASS``), a one-paragraph
    ``summary``, ``constants`` (name -> int or float) and ``layouts`` (name -> :func:`layout`)."""

    prefix: str
    summary: str
    constants: dict[str, int | float]
    layouts: dict[str, Layout]


def layout(*fields: tuple[str, SizeSpec]) -> Layout:
    """A layout from ``(name, size)`` pairs, in their order in the array (see the module docstring)."""
    return tuple(Field(name, _size(size)) for name, size in fields)


def _size(size: SizeSpec) -> Terms | None:
    if size is None or isinstance(size, dict):
        return size
    if isinstance(size, int):
        return {"": size}
    if isinstance(size, str):
        return {size: 1}
    per, count = size
    return {count: per}


def offsets(fields: Layout, **counts: int) -> dict[str, int]:
    """``{field name: offset}`` in doubles for the given counts (``n=4``), and ``"SIZE"``, the length
    (unless the last field is open-ended)."""
    return {name: sum(per * (counts[count] if count else 1) for count, per in terms.items())
            for name, terms in _terms(fields).items()}


def size(fields: Layout, **counts: int) -> int:
    """The length of a layout's array, in doubles, for the given counts."""
    return offsets(fields, **counts)["SIZE"]


def _terms(fields: Layout) -> dict[str, Terms]:
    """``{field name: {count: doubles per count, "": constant}}``, the offsets as sums, and ``"SIZE"``."""
    found: dict[str, Terms] = {}
    at: Terms = {}
    for field in fields:
        found[field.name] = dict(at)
        if field.size is None:
            return found
        for count, per in field.size.items():
            at[count] = at.get(count, 0) + per
    found["SIZE"] = at
    return found


def header_text(header: Header) -> str:
    """The C header of ``header`` (:class:`Header`), as :func:`write_header` writes it."""
    guard = f"{header.prefix}_H"
    lines = ["/* Generated from layout.py beside this file by `python -m cdpr.native.layout`: edit that, not this.",
             " *", *(f" * {line}".rstrip() for line in header.summary.strip().splitlines()), " */",
             f"#ifndef {guard}", f"#define {guard}", ""]
    lines += [f"#define {header.prefix}_{name} {_literal(value)}" for name, value in header.constants.items()]
    for name, fields in header.layouts.items():
        described = textwrap.wrap(f"{name.lower()}: {', '.join(map(_described, fields))}", 105)
        lines += ["", *(f"{'/*' if k == 0 else ' *'} {line}" for k, line in enumerate(described))]
        lines[-1] += " */"
        lines += [f"#define {header.prefix}_{name}_{field.upper()}{_expression(terms)}"
                  for field, terms in _terms(fields).items()]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _literal(value: int | float) -> str:
    text = repr(value) if isinstance(value, float) else str(value)
    return f"({text})" if value < 0 else text


def _described(field: Field) -> str:
    if field.size is None:
        return f"{field.name}[...]"
    parts = [(str(per) if not count else count if per == 1 else f"{per} {count}")
             for count, per in field.size.items()]
    return field.name if parts == ["1"] else f"{field.name}[{' + '.join(parts)}]"


def _expression(terms: Terms) -> str:
    """`` 4`` for a constant offset, ``(n) (4 + 2 * (n))`` for one that depends on counts."""
    counts = [count for count, per in terms.items() if count and per]
    constant = terms.get("", 0)
    if not counts:
        return f" {constant}"
    parts = [str(constant)] if constant else []
    parts += [f"({count})" if terms[count] == 1 else f"{terms[count]} * ({count})" for count in counts]
    sum_ = " + ".join(parts)
    return f"({', '.join(counts)}) {sum_ if len(parts) == 1 and terms[counts[0]] == 1 else f'({sum_})'}"


def header_path(module: ModuleType) -> Path:
    """Where the header of a twin's layout module (with a ``HEADER``) lies: beside the module."""
    assert module.__file__ is not None, f"{module.__name__} is not a file"
    return Path(module.__file__).parent / FILE


def write_header(module: ModuleType) -> Path:
    """Write the header of a twin's layout module beside it; returns its path."""
    path = header_path(module)
    path.write_text(header_text(module.HEADER), encoding="utf-8")
    return path


def layout_modules() -> list[ModuleType]:
    """Every twin's layout module: ``cdpr.<package>.layout`` for each ``layout.py`` of the ``cdpr`` packages."""
    root = Path(__file__).parent.parent
    return [importlib.import_module(f"cdpr.{path.parent.name}.layout") for path in sorted(root.glob("*/layout.py"))
            if path.parent.name != "native"]


if __name__ == "__main__":
    for module in layout_modules():
        write_header(module)
