"""Vertical irregularity: spectra, random and measured profiles, roughness, isolated defects.

Every irregularity object answers one question: what is the vertical deviation ``Z0`` [m]
under a wheel? ::

    obj.deviation(position, travelled, wheel_index) -> ndarray

``position`` [m] is where the wheels are along the track (any shape), ``travelled`` [m] the
distance each wheel has rolled since the start (same shape), ``wheel_index`` the global wheel
number (0-based, vehicle by vehicle, front wheel first). Track defects (random profile,
measured profile, roughness, dipped joint, corrugation) depend on ``position`` only; a wheel
flat depends on ``travelled`` and on the wheel it sits on.

Conventions
-----------
- SI units throughout: metres, rad/m for the spatial angular frequency ``Omega``.
- ``Z0`` is positive **downward**: a dip in the rail or a flat on the wheel gives ``Z0 > 0``,
  which reduces the wheel--rail compression in the contact law
  ``P = C_H max(0, Zw - Zr - Z0)^(3/2)`` (paper eq. 24).
- Spectra are one-sided power spectral densities ``S(Omega)`` in m^2/(rad/m) over
  ``Omega > 0``, so that the variance of the profile is ``int S(Omega) dOmega``.
- Objects are immutable and validated on construction; ``a + b`` superposes two
  irregularities (:class:`CombinedIrregularity`); ``obj.to_dict()`` and :func:`from_dict`
  write and read the plain-data form; ``obj.shortest_wavelength`` [m] is the shortest
  wavelength it contains (``math.inf`` for none).

Modules: :mod:`~railviz.irregularity.spectra` (the spectrum registry),
:mod:`~railviz.irregularity.random_profile`, :mod:`~railviz.irregularity.measured`,
:mod:`~railviz.irregularity.roughness`, :mod:`~railviz.irregularity.defects`,
:mod:`~railviz.irregularity.resolution`, :mod:`~railviz.irregularity.parsing` (command-line
options), :mod:`~railviz.irregularity.base` (contract, sum, plain data). See
``docs/irregularity.md`` for the formulas, constants and their sources.
"""

# Each module's __all__ is its public part; the package offers the union of them.
from .base import *  # noqa: F403
from .base import __all__ as _base
from .defects import *  # noqa: F403
from .defects import __all__ as _defects
from .measured import *  # noqa: F403
from .measured import __all__ as _measured
from .parsing import *  # noqa: F403
from .parsing import __all__ as _parsing
from .random_profile import *  # noqa: F403
from .random_profile import __all__ as _random_profile
from .resolution import *  # noqa: F403
from .resolution import __all__ as _resolution
from .roughness import *  # noqa: F403
from .roughness import __all__ as _roughness
from .spectra import *  # noqa: F403
from .spectra import __all__ as _spectra

__all__ = [*_spectra, *_roughness, *_base, *_random_profile, *_measured, *_defects,
           *_resolution, *_parsing]
