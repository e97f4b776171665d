"""Refused input and the exit codes: every layer refuses the same way, the CLI prints it."""

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_REFUSED = 2


class Refused(Exception):
    """Input that is refused (exit 2): config file, command line, run folder."""

    def __init__(self, message, path=None, line=None):
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line

    def __str__(self):
        if self.path is not None and self.line is not None:
            return f"{self.path}:{self.line}: {self.message}"
        return self.message
