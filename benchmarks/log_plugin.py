"""The paper's log barrier written as a plug-in would write it: the same closed loop as the
built-in ``tv-asymmetric-blf`` through the generated fast path, so that a benchmark of the two
measures the generated path alone, not another design's dynamics."""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.designs import TimeVaryingAsymmetricBarrier


class LogBarrierPlugin(TimeVaryingAsymmetricBarrier):
    name = "log-barrier-plugin"
    summary = "the paper's design, as a plug-in (benchmarks/log_plugin.py)"

    @staticmethod
    def shape(xi: Any) -> Any:
        return -0.5 * np.log1p(-xi * xi)

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        return xi / (1.0 - xi * xi)

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        return -0.5 * np.log(gap * (2.0 - gap))

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        return xi / (gap * (2.0 - gap))
