"""The scenario space, stated once, and the ways to draw from it.

:data:`DISTRIBUTION` and :data:`STATE_DISTRIBUTION` hold every range and probability;
:func:`scenarios` and :func:`sampled_states` draw from the same ranges with Hypothesis. No
compiled code: the velocity of a sampled state is placed against an ``alpha`` passed in.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.scenarios._space import COS_LIMIT as COS_LIMIT
    from verification.scenarios._space import DISTRIBUTION as DISTRIBUTION
    from verification.scenarios._space import NEAR_ESTIMATE as NEAR_ESTIMATE
    from verification.scenarios._space import STATE_DISTRIBUTION as STATE_DISTRIBUTION
    from verification.scenarios._space import STATE_SCALES as STATE_SCALES
    from verification.scenarios._space import STATE_UNITS as STATE_UNITS
    from verification.scenarios._space import TORQUE_LIMIT as TORQUE_LIMIT
    from verification.scenarios._space import XI_BANDS as XI_BANDS
    from verification.scenarios._space import AlphaAt as AlphaAt
    from verification.scenarios._space import SampledStates as SampledStates
    from verification.scenarios._space import design_base as design_base
    from verification.scenarios._space import fits as fits
    from verification.scenarios._space import reachable as reachable
    from verification.scenarios._space import reference_room as reference_room
    from verification.scenarios._space import span as span
    from verification.scenarios._space import states_from_units as states_from_units
    from verification.scenarios._space import xi_fraction as xi_fraction
    from verification.scenarios._strategies import constraints as constraints
    from verification.scenarios._strategies import gains as gains
    from verification.scenarios._strategies import initial_position as initial_position
    from verification.scenarios._strategies import references as references
    from verification.scenarios._strategies import robots as robots
    from verification.scenarios._strategies import sampled_states as sampled_states
    from verification.scenarios._strategies import scenarios as scenarios
    from verification.scenarios._strategies import torque_limits as torque_limits

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
