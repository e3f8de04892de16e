"""The shared schema helpers of every file the package reads (scenarios, studies, airframe
parameter files): the strict pydantic base, validation into one-line errors naming the file and
the field, and YAML loading that refuses repeated keys. Neutral: it imports nothing of the
package but its errors, so every schema (config/, the airframe's parameter file) builds on it."""

from __future__ import annotations

import re
import types
import typing
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from uavform.errors import InputError


class Strict(BaseModel):
    """Base of every scenario section: strict types, unknown keys refused, no NaN or inf, frozen."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)


def _field_path(loc) -> str:
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path += f".{part}" if path else str(part)
    return path or "<top level>"


def _bare(annotation):
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _member_tag(member, part) -> bool:
    """Whether loc part ``part`` is pydantic's tag of union member ``member`` (its class
    name, or its container's: 'SeedRange', 'list[constrained-int]')."""
    name = getattr(typing.get_origin(member) or member, "__name__", "")
    return isinstance(part, str) and bool(name) and (part == name or part.split("[")[0] == name)


def _clean_loc(model, loc) -> tuple[list, int | None]:
    """An error location as the file's field path, without pydantic's union-member tags and
    validator names (they say how the schema is built, not where the file is wrong); and
    the length of the path where a union member's tag was dropped (None if none was)."""
    out, node, union_at = [], model, None
    for part in loc:
        if isinstance(part, str) and part.startswith("function-"):
            continue
        node = _bare(node)
        if typing.get_origin(node) in (typing.Union, types.UnionType):
            members = [_bare(m) for m in typing.get_args(node) if m is not type(None)]
            tagged = next((m for m in members if _member_tag(m, part)), None)
            if tagged is not None:
                node = tagged
                union_at = len(out) if union_at is None else union_at
                continue
            node = members[0] if len(members) == 1 else None
        out.append(part)
        if isinstance(node, type) and issubclass(node, BaseModel):
            field = node.model_fields.get(part)
            node = field.annotation if field is not None else None
        elif typing.get_origin(node) in (list, dict):
            node = typing.get_args(node)[-1] if typing.get_args(node) else None
        else:
            node = None
    return out, union_at


def _first_error(exc: ValidationError, source, model=None) -> InputError:
    errors = exc.errors()
    cleaned = [_clean_loc(model, e["loc"]) for e in errors]
    locs = [loc for loc, _ in cleaned]
    union_at = cleaned[0][1]
    best, candidates = 0, [0]
    if union_at is not None:
        # a value that fits no member of a union gets one error per member: report the member
        # it came closest to (the deepest location), with the alternatives at that location
        root = locs[0][:union_at]
        candidates = [k for k, loc in enumerate(locs) if loc[:union_at] == root]
        best = max(candidates, key=lambda k: len(locs[k]))
        if errors[best]["type"] == "missing":  # a misspelt key is also its right spelling missing:
            # the misspelling beside it is what the user has to find
            best = next((k for k in candidates if errors[k]["type"] == "extra_forbidden"
                         and locs[k][:-1] == locs[best][:-1]), best)
    err, loc = errors[best], locs[best]
    same = [errors[k]["msg"] for k in candidates if locs[k] == loc and errors[k]["msg"] != err["msg"]]
    msg = " or ".join([err["msg"]] + [m.removeprefix("Input should be ") for m in same])
    msg = re.sub(r" or instance of \w+", "", msg)
    err = {**err, "msg": msg}
    got = err.get("input")
    got_text = "" if err["type"] == "missing" else f" (got {got!r})"
    if len(got_text) > 80:
        got_text = got_text[:77] + "...)"
    return InputError(source, _field_path(loc), f"{err['msg']}{got_text}")


def validate_file_model(model, data, source, what: str):
    """``model`` validated from a file's parsed YAML, every failure an InputError."""
    if not isinstance(data, dict):
        raise InputError(source, "<top level>", f"a mapping of {what} sections (got {type(data).__name__})")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, source, model) from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe loader that rejects a key repeated in one mapping (PyYAML keeps the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                repeated = key in seen
            except TypeError:  # unhashable: the base class reports it
                continue
            if repeated:
                raise yaml.constructor.ConstructorError(
                    None, None, f"found duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


def load_yaml(path) -> object:
    """Read a YAML file, turning I/O and syntax errors into InputError."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(path, "<file>", "an existing file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "<file>", f"a readable UTF-8 text file ({exc.__class__.__name__})") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise InputError(path, "<file>", f"valid YAML{where}: {getattr(exc, 'problem', None) or exc}") from None
    except (ValueError, OverflowError, RecursionError) as exc:  # e.g. an impossible date, deep nesting
        raise InputError(path, "<file>", f"valid YAML ({exc.__class__.__name__}: {str(exc)[:80]})") from None
