"""Urban fire model (paper section 3.1; docs/model.md "Fire model").

Public API::

    risk_map(city, cfg) -> RiskMap                 # B, N, P_base (eq. 4), suitable buildings
    f_h(z_m)                                       # eq. 5
    sample_fires(city, cfg, seed, days) -> DataFrame  # the Poisson event stream
"""

# The names load on first use (lazy_loader, SPEC 1), from the imports in __init__.pyi (which
# type checkers and IDEs read): a config check imports the
# fire model's config schema alone, without pandas and numba.
import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
