"""The one error type that the command line turns into a one-line message and exit status 2."""


class SemisharpError(Exception):
    """A user-facing error: bad input, bad option, unavailable resource.

    ``str(err)`` is the complete one-line message, e.g. ``"mesh.obj:12: face index 0 ..."``.
    """

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        if path is not None:
            where = f"{path}:{line}" if line is not None else f"{path}"
            message = f"{where}: {message}"
        super().__init__(message)
