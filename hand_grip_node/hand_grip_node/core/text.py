"""Strings from requests as they may appear in logs and replies (issue 12).

A preset name with a newline once wrote a forged ``[ERROR] ... [hand_grip]: ...`` line into the
node's log, ANSI escapes passed raw and a 100 kB name was echoed in full.  Every request string
that reaches a log line or a reply goes through :func:`echo`; :func:`printable` is the safety
net for whole log lines (exception texts).  No ROS in here.
"""
from __future__ import annotations

import math

# Characters of a request's string (a preset name) echoed into a log line or a reply: longer
# than any preset name in config/handles.yaml (<= 12), short enough that a 100 kB name cannot
# flood every log and reply. Longer strings are cut and say how long they were.
ECHO_LIMIT = 64


def echo(text) -> str:
    """A request's string for a log or a reply: quoted, control characters (newlines, ANSI
    escapes, ...) shown as escapes instead of acting, cut at ECHO_LIMIT characters."""
    text = str(text)
    shown = repr(text[:ECHO_LIMIT])
    return shown if len(text) <= ECHO_LIMIT else f"{shown}... ({len(text)} characters)"


def printable(text) -> str:
    """``text`` with every non-printable character escaped (newlines included)."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def force_label(max_force: float, static_force: float) -> str:
    """'F_max 48.3 N, F_static 181.9 N (F_max/F_static 0.27)': the simulated maximum force beside
    the largest force the same contacts could hold (the physics certificate's LP)."""
    text = f"F_max {float(max_force):.1f} N"
    if math.isinf(static_force):
        return text + ", F_static unbounded"
    if static_force > 0:
        return text + f", F_static {static_force:.1f} N (F_max/F_static {max_force / static_force:.2f})"
    if static_force == 0:
        return text + ", F_static 0 N (the contacts hold no pull)"
    return text   # NaN: not computed
