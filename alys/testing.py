"""``alys.testing``: the public face of :mod:`alys.numerics.testing` (needs ``pip install 'alys[test]'``).

See :mod:`alys.numerics.testing` for the strategies and assertions.
"""
from alys.numerics.testing import (DEFAULT_MARGIN, REGIME_EXPONENTS, REGIMES, RESIDUAL_KINDS, SIGMAS,
                              THRESHOLD_KINDS, assert_close_to_reference, assert_flow_curve_regime,
                              assert_power_law, budget, critical_alpha, models, rate_laws, residuals, shear_rates,
                              thresholds)

__all__ = ["budget", "models", "thresholds", "residuals", "rate_laws", "shear_rates", "critical_alpha",
           "assert_power_law", "assert_flow_curve_regime", "assert_close_to_reference",
           "SIGMAS", "DEFAULT_MARGIN", "REGIME_EXPONENTS", "REGIMES", "RESIDUAL_KINDS", "THRESHOLD_KINDS"]
