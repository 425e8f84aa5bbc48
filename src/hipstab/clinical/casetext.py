"""Set ``[remodeling]`` keys (months_per_T, a fitted law parameter) in a case file's text,
keeping its comments and layout."""

from __future__ import annotations

import re

from hipstab.config.case import loads

_HEADER = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")


def with_months_per_T(text: str, value: float, file: str = "<case>") -> str:
    """``text`` with ``months_per_T = value`` in its ``[remodeling]`` table (replaced if there,
    added after the header if not, the table appended if the case has none); the result is
    parsed back and must give ``value`` (InputError naming ``file`` otherwise)."""
    return with_remodeling(text, {"months_per_T": value}, file)


def with_remodeling(text: str, values: dict[str, float], file: str = "<case>") -> str:
    """``text`` with each ``[remodeling]`` key of ``values`` set as :func:`with_months_per_T`
    sets months_per_T; parsed back, each must give its value."""
    for key, value in values.items():
        text = _set(text, key, value)
    case = loads(text, file)
    for key, value in values.items():
        if getattr(case.remodeling, key) != value:
            raise ValueError(f"{file}: {key} did not take the value {value!r}")
    return text


def _set(text: str, key: str, value: float) -> str:
    lines = text.splitlines()
    line = f"{key} = {value!r}            # fitted by hipstab calibrate"
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    start = next((i for i, ln in enumerate(lines) if (m := _HEADER.match(ln)) and m.group(1).strip() == "remodeling"),
                 None)
    if start is None:
        lines += ["", "[remodeling]", line]
    else:
        end = next((i for i in range(start + 1, len(lines)) if _HEADER.match(lines[i])
                    or lines[i].lstrip().startswith("[[")), len(lines))
        at = next((i for i in range(start + 1, end) if pattern.match(lines[i])), None)
        if at is None:
            lines.insert(start + 1, line)
        else:
            lines[at] = line
    return "\n".join(lines) + "\n"
