"""Errors the front end turns into one line and an exit code.

`InputError` (exit 2) is bad input: it names the field and says how to fix it.
`PlatformError` (exit 3) is the environment: no usable OpenCL platform or device.
"""


class FredholmError(Exception):
    exit_code = 1


class InputError(FredholmError, ValueError):
    """A field of a scene, a case parameter or a command-line option is invalid."""

    exit_code = 2

    def __init__(self, field: str, problem: str, fix: str = ""):
        self.field = field
        self.problem = problem
        self.fix = fix
        msg = f"{field}: {problem}"
        if fix:
            msg += f"; {fix}"
        super().__init__(msg)


class PlatformError(FredholmError, RuntimeError):
    """No OpenCL platform or device could be used."""

    exit_code = 3
