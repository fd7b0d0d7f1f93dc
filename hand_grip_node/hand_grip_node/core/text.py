"""Strings from requests as they may appear in logs and replies (issue 12).

A preset name with a newline once wrote a forged ``[ERROR] ... [hand_grip]: ...`` line into the
node's log, ANSI escapes passed raw and a 100 kB name was echoed in full.  Every request string
that reaches a log line or a reply goes through :func:`echo`; :func:`printable` is the safety
net for whole log lines (exception texts).  No ROS in here.
"""
from __future__ import annotations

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
