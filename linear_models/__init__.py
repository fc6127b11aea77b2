"""Linear periodic model of a tube with a two-blade rotor, and stability methods.

General API for any periodic second-order system::

    from linear_models import PeriodicSystem, floquet, hill

(Because of this re-export, ``linear_models.floquet`` and ``linear_models.hill`` as package
attributes are the functions; import the modules with ``from linear_models.floquet import ...``.)
"""

from .floquet import floquet
from .hill import hill
from .periodic import PeriodicSystem, PeriodicSystemError

__all__ = ["PeriodicSystem", "PeriodicSystemError", "floquet", "hill"]
