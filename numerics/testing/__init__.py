"""Tools for property-based tests of scaling claims, for this model and for your own.

Needs hypothesis (``pip install 'alys[test]'``); importing without it raises
``alys.core.errors.MissingExtra`` (an ``ImportError``). Also available as ``alys.testing``.

Modules
-------
strategies  hypothesis strategies of valid models: models, thresholds, residuals, rate_laws, shear_rates
assertions  assert_power_law, assert_flow_curve_regime, assert_close_to_reference

Examples
--------
>>> from hypothesis import given, settings
>>> from alys.numerics.testing import models, assert_flow_curve_regime
>>> @settings(max_examples=5)
... @given(models(regime="below", residual="full", thresholds="dirac"))
... def test_half_law(model):
...     assert_flow_curve_regime(model, "below")
"""
try:
    from hypothesis import strategies as _strategies     # the optional dependency, checked once here
except ImportError:
    from alys.core.errors import MissingExtra
    raise MissingExtra("hypothesis", "test", "alys.numerics.testing") from None
del _strategies

from .assertions import (DEFAULT_MARGIN, REGIME_EXPONENTS, SIGMAS, assert_close_to_reference,
                         assert_flow_curve_regime, assert_power_law)
from .strategies import (REGIMES, RESIDUAL_KINDS, THRESHOLD_KINDS, budget, critical_alpha, models,
                         rate_laws, residuals, shear_rates, thresholds)

__all__ = ["budget", "models", "thresholds", "residuals", "rate_laws", "shear_rates", "critical_alpha",
           "assert_power_law", "assert_flow_curve_regime", "assert_close_to_reference",
           "SIGMAS", "DEFAULT_MARGIN", "REGIME_EXPONENTS", "REGIMES", "RESIDUAL_KINDS", "THRESHOLD_KINDS"]
