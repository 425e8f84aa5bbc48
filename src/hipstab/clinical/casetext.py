"""Set ``[remodeling] months_per_T`` in a case file's text, keeping its comments and layout."""

from __future__ import annotations

import re

from hipstab.config.case import loads

_HEADER = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*months_per_T\s*=")


def with_months_per_T(text: str, value: float, file: str = "<case>") -> str:
    """``text`` with ``months_per_T = value`` in its ``[remodeling]`` table (replaced if there,
    added after the header if not, the table appended if the case has none); the result is
    parsed back and must give ``value`` (InputError naming ``file`` otherwise)."""
    lines = text.splitlines()
    line = f"months_per_T = {value!r}            # calendar months per T (hipstab calibrate)"
    start = next((i for i, ln in enumerate(lines) if (m := _HEADER.match(ln)) and m.group(1).strip() == "remodeling"),
                 None)
    if start is None:
        lines += ["", "[remodeling]", line]
    else:
        end = next((i for i in range(start + 1, len(lines)) if _HEADER.match(lines[i])
                    or lines[i].lstrip().startswith("[[")), len(lines))
        at = next((i for i in range(start + 1, end) if _KEY.match(lines[i])), None)
        if at is None:
            lines.insert(start + 1, line)
        else:
            lines[at] = line
    out = "\n".join(lines) + "\n"
    case = loads(out, file)
    if case.remodeling.months_per_T != value:
        raise ValueError(f"{file}: months_per_T did not take the value {value!r}")
    return out
