"""Linear periodic model of a tube with a two-blade rotor, and stability methods.

General API for any periodic second-order system::

    from linear_models import PeriodicSystem, floquet, hill
"""

from .periodic import PeriodicSystem, PeriodicSystemError

__all__ = ["PeriodicSystem", "PeriodicSystemError"]

try:  # the stability methods are added module by module
    from .floquet import floquet  # noqa: F401

    __all__.append("floquet")
except ImportError:  # pragma: no cover
    pass
try:
    from .hill import hill  # noqa: F401

    __all__.append("hill")
except ImportError:  # pragma: no cover
    pass
