"""The project's own user-error type.

:class:`UserError` is what validation raises for bad input a person typed or passed (an option,
an argument, a file that is damaged): the command line catches it and prints one line naming
what was wrong and what is allowed, while any other exception is a bug and keeps its traceback.
It subclasses :class:`ValueError`, so code that catches ``ValueError`` keeps working.
"""

from __future__ import annotations


class UserError(ValueError):
    """Bad input from the user: the message names the argument, the value and what is allowed."""
