"""Command-line flags made from frozen config dataclasses, and the checks every command shares.

A config dataclass is the one place a setting's name, type, default and meaning live; the CLI
derives its flags from it instead of restating them::

    add_config_flags(parser, ExtractionConfig, only=("r_o", "r_b"))   # --r-o, --r-b
    cfg = config_from_args(ExtractionConfig, args)                      # ExtractionConfig(r_o=..., r_b=...)

The help of a flag is the field's entry in the class docstring's ``Attributes:`` section, or the
``#:`` comment above the field (or a ``help`` the caller passes). Types map to argparse as:
``int``/``float``/``str`` -> ``type=``; ``bool`` -> ``store_true``; ``tuple[X, ...]`` -> ``nargs="*"``
(an empty list keeps the default).
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import os
import re
import tempfile
import types
import typing
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path

from glovla.io import missing_dirs


def print_json(obj) -> None:
    print(json.dumps(obj, indent=2))


# ----------------------------------------------------------------------------- flags from configs
def flag_name(field: str) -> str:
    """``"r_o"`` -> ``"--r-o"``."""
    return "--" + field.replace("_", "-")


@lru_cache(maxsize=None)
def field_docs(cls) -> dict[str, str]:
    """``{field: one-line help}`` from ``cls``'s docstring ``Attributes:`` section and the ``#:``
    comments above its fields (the comment wins: it sits next to the field)."""
    docs: dict[str, str] = {}
    doc = inspect.getdoc(cls) or ""
    m = re.search(r"^Attributes:\n((?:[ \t]+.*\n?|\n)+)", doc, flags=re.M)
    if m:
        current = None
        for line in m.group(1).splitlines():
            hit = re.match(r"^\s{2,6}(\w+)(?: \([^)]*\))?:\s*(.*)$", line)
            if hit and hit.group(1) in {f.name for f in dataclasses.fields(cls)}:
                current = hit.group(1)
                docs[current] = hit.group(2).strip()
            elif current and line.strip():
                docs[current] += " " + line.strip()
            elif not line.strip():
                current = None
    try:
        src = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):
        return docs
    comment: list[str] = []
    for line in src:
        s = line.strip()
        if s.startswith("#:"):
            comment.append(s[2:].strip())
            continue
        hit = re.match(r"^(\w+)\s*:", s)
        if hit and comment and hit.group(1) in {f.name for f in dataclasses.fields(cls)}:
            docs[hit.group(1)] = " ".join(comment)
        comment = []
    return docs


def _default(field: dataclasses.Field):
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return None


def add_config_flags(parser: argparse.ArgumentParser, cls, *, only: Iterable[str] | None = None,
                     exclude: Iterable[str] = (), defaults: Mapping | None = None,
                     help: Mapping[str, str] | None = None, choices: Mapping[str, Iterable] | None = None,
                     required: Iterable[str] = (), metavar: Mapping[str, str] | None = None) -> None:
    """Add one flag per field of the dataclass ``cls`` (all, or ``only`` those, in that order).

    ``defaults``: per-command defaults that replace the dataclass's (the dataclass stays the
    library's default); ``help``/``choices``/``metavar``: per-field extras; ``required``: fields
    the command must be given.
    """
    fields = {f.name: f for f in dataclasses.fields(cls)}
    names = list(only) if only is not None else [n for n in fields if n not in set(exclude)]
    unknown = [n for n in names if n not in fields]
    if unknown:
        raise AssertionError(f"{cls.__name__} has no fields {unknown}")
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    defaults, help, choices, metavar = dict(defaults or {}), dict(help or {}), dict(choices or {}), dict(metavar or {})
    for name in names:
        tp = hints[name]
        default = defaults.get(name, _default(fields[name]))
        text = help.get(name, docs.get(name))
        kw: dict = {"dest": name, "help": text.rstrip(".") if text else None}
        if name in required:
            kw["required"] = True
        else:
            kw["default"] = default
        if name in metavar:
            kw["metavar"] = metavar[name]
        if name in choices:
            kw["choices"] = list(choices[name])
        origin = typing.get_origin(tp)
        if tp is bool:
            kw["action"] = "store_true"
            kw.pop("metavar", None)
        elif origin is tuple:
            item = typing.get_args(tp)[0]
            kw.update(nargs="*", type=item)
        elif origin in (typing.Union, types.UnionType):
            base = [a for a in typing.get_args(tp) if a is not type(None)]
            kw["type"] = base[0]
        else:
            kw["type"] = tp
        if kw.get("help") and "default" in kw and kw["default"] not in (None, (), False, ""):
            shown = " ".join(map(str, kw["default"])) if isinstance(kw["default"], tuple) else kw["default"]
            kw["help"] = f"{kw['help']} (default: {shown})".replace("%", "%%")
        elif kw.get("help"):
            kw["help"] = kw["help"].replace("%", "%%")
        parser.add_argument(flag_name(name), **kw)


def config_values(cls, args: argparse.Namespace, *, only: Iterable[str] | None = None,
                  exclude: Iterable[str] = ()) -> dict:
    """The parsed values of ``cls``'s fields (tuples as tuples; an empty list keeps the default)."""
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        if (only is not None and f.name not in only) or f.name in set(exclude) or not hasattr(args, f.name):
            continue
        value = getattr(args, f.name)
        if typing.get_origin(hints[f.name]) is tuple:
            if value is None or (isinstance(value, list) and not value):
                continue
            value = tuple(value)
        out[f.name] = value
    return out


def config_from_args(cls, args: argparse.Namespace, *, only: Iterable[str] | None = None,
                     exclude: Iterable[str] = (), **extra):
    """``cls(**parsed fields, **extra)``: the dataclass validates the values."""
    return cls(**config_values(cls, args, only=only, exclude=exclude), **extra)


def parse_overrides(cls, flag: str, items) -> dict:
    """``["z_p=0.2", "rho_o=0.01,0"]`` -> keyword overrides of the frozen dataclass ``cls``, validated
    by building one (so a bad value fails here, not in the workers)."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out = {}
    for item in items or []:
        key, sep, val = item.partition("=")
        if not sep or key not in fields:
            raise ValueError(f"{flag} {item!r}: expected NAME=VALUE with NAME one of {sorted(fields)}")
        default = getattr(cls(), key)
        try:
            if isinstance(default, tuple):
                out[key] = tuple(float(v) for v in val.split(","))
            elif isinstance(default, str):
                out[key] = val
            elif isinstance(default, int):
                out[key] = int(val)
            else:
                out[key] = float(val)
        except ValueError:
            raise ValueError(f"{flag} {item!r}: {val!r} is not a valid value for {key} "
                             f"(default {default!r})") from None
    try:
        cls(**out)
    except ValueError as exc:
        raise ValueError(f"{flag}: {exc}") from None
    return out


def index_set(spec: str) -> list[int]:
    """``"40-49"``, ``"3,7"``, ``"0-4,9"`` or ``""`` -> sorted distinct indices (>= 0)."""
    out: set[int] = set()
    for part in filter(None, (p.strip() for p in spec.split(","))):
        lo, sep, hi = part.partition("-")
        try:
            a, b = int(lo), int(hi if sep else lo)
        except ValueError:
            raise ValueError(f"bad index list {spec!r}: use e.g. 40-49 or 3,7") from None
        if a < 0 or b < a:
            raise ValueError(f"bad index range {part!r} in {spec!r}")
        out.update(range(a, b + 1))
    return sorted(out)


# ----------------------------------------------------------------------------- checks before any work
#: Numeric arguments, wherever a command has them: the range a value must lie in (None: open).
NUMERIC_RANGES = {
    "workers": (1, None), "episodes": (1, None), "runs": (1, None), "num": (1, None), "demos": (1, None),
    "steps": (1, None), "train_steps": (1, None), "first_run": (0, None), "init": (0, None),
    "videos": (0, None), "threads": (0, None), "frames": (1, None), "samples": (1, None), "fps": (1, None),
    "image_size": (16, 1024), "tol": (0, None), "eta": (0, None), "max_steps": (1, None),
}


def check_numbers(args) -> None:
    """Every numeric argument in its range (:data:`NUMERIC_RANGES`), before any work or directory."""
    for name, (lo, hi) in NUMERIC_RANGES.items():
        value = getattr(args, name, None)
        if not isinstance(value, int | float) or isinstance(value, bool):  # absent, a list, a path, a flag
            continue
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            want = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise ValueError(f"{flag_name(name)} {value}: must be {want}")


def check_outputs(args) -> None:
    """Every output path of a command, checked before any work: one place, one message style.

    ``args.outputs`` (set per subcommand) maps an argument to ``"dir"`` (created if missing; must
    not be a file) or ``"file"`` (its directory must exist; must not be a directory). Either must
    be writable: a read-only file system or a missing permission fails here, not after the work.
    """
    for name, kind in getattr(args, "outputs", {}).items():
        value = getattr(args, name, None)
        if not value:
            continue
        flag = flag_name(name)
        path = Path(value)
        if kind == "dir" and path.exists() and not path.is_dir():
            raise ValueError(f"{flag} {value}: exists and is not a directory (give a directory)")
        if kind == "file":
            if path.is_dir():
                raise ValueError(f"{flag} {value}: is a directory (give a file name)")
            if not path.absolute().parent.is_dir():
                raise ValueError(f"{flag} {value}: directory {path.absolute().parent} does not exist")
        base = missing_dirs(path if kind == "dir" else path.absolute().parent)[1]
        if not base.is_dir():
            raise ValueError(f"{flag} {value}: {base} is not a directory")
        if not os.access(base, os.W_OK):
            raise PermissionError(f"{flag} {value}: {base} is not writable (read-only file system or no "
                                  f"permission); write somewhere else")
        try:  # what os.access cannot tell: a file system that takes no files (/proc, a full disk's inodes)
            with tempfile.TemporaryFile(dir=base):
                pass
        except OSError as exc:
            raise PermissionError(f"{flag} {value}: cannot create files in {base} ({exc.strerror or exc}); "
                                  f"write somewhere else") from None
