"""The one exception for input a user can fix.

``InputError`` is raised for a bad argument, file, frame, model or results file: its message
names what is wrong. The command line prints it on one line with exit status 2. Any other
exception is a bug and keeps its traceback. It is a ``ValueError``, so callers that catch
``ValueError`` keep working.
"""


class InputError(ValueError):
    """Input a user can fix (an argument, a file, a frame, a model); the message names it."""
