"""The package's exceptions: every bad input raises one of these, naming what is wrong.

Each is a :class:`SnsVsQpError` (a ValueError): ``except SnsVsQpError`` catches any input
the package rejects, and the command line prints it as one line (docs/library.md).
"""


class SnsVsQpError(ValueError):
    """An input the package rejects; the message names the field and the offending value."""


class ProblemError(SnsVsQpError):
    """A problem (or a problem file, or a set, or the numbers given to build one) is malformed.

    The message names the field, the file and line or index when there is one, and the
    offending value.
    """


class MethodError(SnsVsQpError):
    """A method name, backend or option is unknown or unusable."""


class RunFolderError(SnsVsQpError):
    """A run cannot go ahead as asked: a setting of it is out of range, or its folder, or a file
    in it (``results.parquet``, ``run.json``), is missing, in the way or malformed."""
