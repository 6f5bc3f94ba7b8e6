"""The exceptions of formpursuit: one per exit class of the command-line tool.

========================  =========================  ============================
exception                 CLI exit code              raised when
========================  =========================  ============================
``UsageError``            2                          an option is invalid
``ScenarioError``         3                          the scenario is invalid
``DesignError``           4                          the nominal design is infeasible
``NumericalError``        5                          a numerical routine failed
========================  =========================  ============================

All derive from :class:`FormpursuitError`; ``UsageError`` and ``ScenarioError`` are also
``ValueError``.
"""

from __future__ import annotations

__all__ = ["FormpursuitError", "UsageError", "ScenarioError", "DesignError", "NumericalError"]


class FormpursuitError(Exception):
    """Base class of every error the formpursuit library reports."""


class UsageError(FormpursuitError, ValueError):
    """An invalid option value (the CLI's exit code 2), e.g. ``method="rk4"`` or ``dt <= 0``."""


class ScenarioError(FormpursuitError, ValueError):
    """An invalid scenario (the CLI's exit code 3).

    Attributes:
        path: the JSON path of the offending value, e.g. ``"drones[2] (id 3).formation.Phi"``;
            empty for errors of the whole file (unreadable, not JSON).
    """

    def __init__(self, message: str, path: str = "") -> None:
        super().__init__(message)
        self.path: str = path


class DesignError(FormpursuitError):
    """The nominal design is infeasible (the CLI's exit code 4): an assumption of the graph
    fails, poles cannot be placed, or a nominal closed-loop matrix is not Hurwitz."""


class NumericalError(FormpursuitError):
    """A numerical routine failed (the CLI's exit code 5), e.g. the integrator gave up on a
    stable network."""
