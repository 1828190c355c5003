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
    "UnstablePoseError",
    "EmptyWorkspaceError",
    "FileFormatError",
    "OptionError",
    "ResolutionError",
    "MissingDependencyError",
]


class VsmlabError(Exception):
    """Base class of every error raised by vsmlab on bad input or failed computation.

    Attributes
    ----------
    exit_status : int
        Exit status of the command line for this error (class attribute): 2 for an :class:`InputError`,
        1 for a :class:`ComputationError`.

    Examples
    --------
    >>> import vsmlab
    >>> try:
    ...     vsmlab.design("5R^RR")
    ... except vsmlab.VsmlabError as exc:
    ...     print(type(exc).__name__, isinstance(exc, KeyError), exc.exit_status)
    UnknownDesignError True 2
    """

    exit_status = 1


class InputError(VsmlabError, ValueError):
    """The input was wrong: a value, option, file or id outside what is allowed."""

    exit_status = 2


class ComputationError(VsmlabError, RuntimeError):
    """The input was valid, but the requested quantity cannot be computed."""

    exit_status = 1


class GeometryError(InputError):
    """Invalid geometry: non-positive or non-finite length, coincident bases, too few legs.

    Raised by :class:`~vsmlab.model.Leg`, :class:`~vsmlab.model.Mechanism`, :func:`~vsmlab.model.design` and
    :func:`~vsmlab.model.symmetric_bases`.  A geometry whose legs cannot meet is *not* this error: it is
    accepted and its results raise :class:`EmptyWorkspaceError`.
    """


class UnknownDesignError(InputError, KeyError):
    """A design id that vsmlab does not know (not one of :data:`vsmlab.DESIGN_IDS`)."""

    def __str__(self):  # KeyError would quote the message
        """The message unquoted (``KeyError.__str__`` would show its ``repr``).

        Returns
        -------
        str
        """
        return str(self.args[0]) if self.args else ""


class SolutionError(InputError):
    """A kinematic solution vector of wrong length or with entries other than 1 and 2.

    Raised by :func:`~vsmlab.model.parse_solution`, so by every function that takes a ``solution``.
    """


class SpringLawError(InputError):
    """A spring law that is not odd, not strictly increasing, not finite, or used outside its domain.

    Raised when a law is built (:func:`~vsmlab.model.validate_spring_law`) and by
    :meth:`~vsmlab.model.SpringLaw.inverse` for a torque beyond ``s(gamma_max)``.
    """


class JointError(InputError):
    """An unknown joint type or a joint without the spring it needs."""


class UnreachablePoseError(InputError):
    """A pose that one of the legs cannot reach (``configure(..., strict=True)``)."""


class SingularPoseError(ComputationError):
    """A pose at or too close to a singularity (condition index below the cut-off, ``strict=True``)."""


class LoadCapacityError(ComputationError):
    """An external load larger than the springs can balance within their deflection bounds."""


class UnstablePoseError(ComputationError):
    """A pose where no admissible preload gives a positive definite ``K_x`` (the geometric term of a load)."""


class EmptyWorkspaceError(ComputationError):
    """A workspace with no point that every leg reaches and that passes the condition filter.

    Raised by :meth:`~vsmlab.analysis.Workspace.require_points` and ``configure(..., strict=True)``;
    :func:`~vsmlab.analysis.wssm` and the tables report an empty workspace as ``wssm = None`` instead.
    """


class FileFormatError(InputError):
    """A malformed mechanism, spring or data file; the message names the file and the key or line."""


class OptionError(InputError):
    """A malformed or inconsistent option value (an unknown preload space or method, an unwritable path)."""


class ResolutionError(InputError):
    """A grid resolution outside the allowed range ``[MIN_RESOLUTION, MAX_RESOLUTION] = [2, 4001]``."""


class MissingDependencyError(InputError, ImportError):
    """An optional dependency of the feature asked for is not installed; the message names the extra."""
