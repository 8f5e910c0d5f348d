"""Values quoted in error messages, cut to a readable length; warnings for the user."""

from __future__ import annotations

import reprlib
import warnings
from typing import Any

#: Characters of a quoted value kept in a message.
MAX_QUOTED_CHARS = 80

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 6
_REPR.maxstring = _REPR.maxother = MAX_QUOTED_CHARS


def shorten(value: Any, limit: int = MAX_QUOTED_CHARS) -> str:
    """A repr of ``value`` of at most about ``limit`` characters.

    Built with :mod:`reprlib`, so a huge or deeply nested value (an expanded YAML alias, a
    binary string) costs no more than its first items.
    """
    text = _REPR.repr(value)
    return text if len(text) <= limit else f"{text[:limit]}..."


class BinsimWarning(UserWarning):
    """Something in the user's input that binsim works around: the command goes on, the user is told
    (the ``binsim`` command prints it as one ``binsim: warning:`` line)."""


def warn(message: str) -> None:
    """Issue ``message`` as a :class:`BinsimWarning`."""
    warnings.warn(message, BinsimWarning, stacklevel=2)
