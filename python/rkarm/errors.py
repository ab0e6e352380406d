"""rkarm's exceptions.

Every error rkarm raises on bad input derives from :class:`RkarmError` and
also from the built-in exception a Python user would expect (``ValueError``
or ``TypeError``), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

from typing import Any


class RkarmError(Exception):
    """Base class of every rkarm error."""


class InvalidArgumentError(RkarmError, ValueError):
    """An argument has a value rkarm cannot use; the message says which and what to change."""


class UnknownMethodError(RkarmError, ValueError):
    """No method has that name or alias; the message lists the closest names."""


class MethodFileError(RkarmError, ValueError):
    """A method file (or a method given as arrays) is malformed; the message names the file and the key."""


class ModelFileError(RkarmError, ValueError):
    """A model file (URDF) is malformed or describes what rkarm's models cannot hold; the message
    names the file and the link, joint or option."""


class ShapeError(RkarmError, ValueError):
    """An array (returned by the right-hand side, or given as input) has the wrong shape."""


class NotSupportedError(RkarmError, NotImplementedError):
    """A combination of options that this version of rkarm does not provide."""


class InternalError(RkarmError, RuntimeError):
    """A bug in rkarm itself (a caught Rust panic). Please report it with the message."""


class Interrupted(KeyboardInterrupt):
    """The run was interrupted (Ctrl-C). ``partial`` holds the result computed so far."""

    def __init__(self, message: str, partial: Any = None) -> None:
        super().__init__(message)
        self.partial = partial


class IdentificationWarning(UserWarning):
    """:func:`rkarm.identify` returned a fit that the data do not support: not converged, explaining little of
    the data, a residual far above the noise level, or parameters the data do not determine. The message gives
    the figures; the fit's ``warning`` attribute keeps it. Escalate to an error with
    ``warnings.simplefilter("error", IdentificationWarning)``."""
