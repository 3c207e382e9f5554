"""The rational barrier ``E(xi) = xi^2 / (1 - xi^2)`` on the paper's limits, as a design plug-in.

Only the shape changes: the limits ``k_a = kc + xd``, ``k_b = kc - xd`` of (12)-(13), the
stabilising function (20), the coupling ``g = -dV1/dz = -E'(xi) / k`` and the adaptation are
the harness's (``controller.designs``), which derives them for any shape with ``E(0) = 0``,
``E > 0`` elsewhere and ``xi E'(xi) >= 0``. The rational barrier grows like ``1 / (1 - xi^2)``
toward ``|xi| = 1``, where the log barrier grows like ``-log(1 - xi^2) / 2``: it pushes back
harder near the edge and is flatter near ``z = 0`` (``E = xi^2 + O(xi^4)``, against
``xi^2 / 2``).

The shape functions are static methods on floats, written with arithmetic only: the same
functions run on numpy arrays in ``controller/`` and are compiled into the harness's fast path.
The ``_at`` forms take ``gap = 1 - |xi|``, which the fast path knows exactly next to the barrier
where ``xi`` itself rounds to 1: ``1 - xi^2 = gap (2 - gap)``.
"""

from __future__ import annotations

from typing import Any

from controller.designs import TimeVaryingAsymmetricBarrier


class RationalBarrier(TimeVaryingAsymmetricBarrier):
    """The paper's asymmetric time-varying limits with the rational barrier."""

    name = "rational-blf"
    summary = (
        "rational barrier E = xi^2 / (1 - xi^2) on the paper's limits (12)-(13): "
        "an example plug-in (examples/rational-barrier)"
    )

    @staticmethod
    def shape(xi: Any) -> Any:
        """``E = xi^2 / (1 - xi^2)``."""
        return xi * xi / (1.0 - xi * xi)

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        """``E' = 2 xi / (1 - xi^2)^2``."""
        return 2.0 * xi / ((1.0 - xi * xi) * (1.0 - xi * xi))

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        """``E`` with ``1 - xi^2 = gap (2 - gap)``."""
        return xi * xi / (gap * (2.0 - gap))

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        """``E'`` with ``1 - xi^2 = gap (2 - gap)``."""
        room = gap * (2.0 - gap)
        return 2.0 * xi / (room * room)
