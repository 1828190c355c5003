"""The exception hierarchy of vsmlab.

Every error that bad input can cause derives from :class:`VsmlabError`, so that a caller (and the CLI)
can catch one class.  Each subclass also derives from the built-in exception a Python user would expect
(``ValueError``, ``KeyError``, ...), so ``except ValueError`` keeps working.

``InputError`` subclasses mean "the input was wrong" (CLI exit status 2); ``ComputationError`` subclasses
mean "the input was well formed but the computation could not be done" (CLI exit status 1).
"""

__all__ = [
    "VsmlabError",
    "InputError",
    "ComputationError",
    "GeometryError",
    "UnknownDesignError",
    "SolutionError",
    "SpringLawError",
    "JointError",
    "UnreachablePoseError",
    "SingularPoseError",
    "LoadCapacityError",
    "EmptyWorkspaceError",
    "FileFormatError",
    "OptionError",
    "ResolutionError",
    "MissingDependencyError",
]


class VsmlabError(Exception):
    """Base class of every error raised by vsmlab on bad input or failed computation."""

    exit_status = 1


class InputError(VsmlabError, ValueError):
    """The input was wrong: a value, option, file or id outside what is allowed."""

    exit_status = 2


class ComputationError(VsmlabError, RuntimeError):
    """The input was valid, but the requested quantity cannot be computed."""

    exit_status = 1


class GeometryError(InputError):
    """Invalid geometry: non-positive or non-finite length, coincident bases, no common workspace."""


class UnknownDesignError(InputError, KeyError):
    """A design id that vsmlab does not know."""

    def __str__(self):  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class SolutionError(InputError):
    """A kinematic solution vector of wrong length or with entries other than 1 and 2."""


class SpringLawError(InputError):
    """A spring law that is not odd, not strictly increasing, not finite, or used outside its domain."""


class JointError(InputError):
    """An unknown joint type or a joint without the spring it needs."""


class UnreachablePoseError(InputError):
    """A pose that one of the legs cannot reach."""


class SingularPoseError(ComputationError):
    """A pose at or too close to a singularity (condition index below the cut-off)."""


class LoadCapacityError(ComputationError):
    """An external load larger than the springs can balance within their deflection bounds."""


class EmptyWorkspaceError(ComputationError):
    """A workspace with no point that every leg reaches and that passes the condition filter."""


class FileFormatError(InputError):
    """A malformed mechanism, spring or data file."""


class OptionError(InputError):
    """A malformed or inconsistent option value."""


class ResolutionError(InputError):
    """A grid resolution outside the allowed range."""


class MissingDependencyError(InputError, ImportError):
    """An optional dependency of the feature asked for is not installed; the message names the extra."""
