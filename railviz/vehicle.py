"""Vehicle models: the 10-degree-of-freedom rail vehicle and trains of them.

The vehicle is the planar model of the paper (section 2.1, eqs. 1–5): a car body with bounce and
pitch, two bogies with bounce and pitch and four wheelsets with bounce, joined by the primary
(bogie–wheelset) and secondary (body–bogie) suspensions. Parameters are whole-vehicle values as
in the paper's tables; ``rail_share`` says what part of the vehicle the modelled rail carries.

Degrees of freedom (downward positive), in this order::

    [Zc, phi_c, Zt1, phi_t1, Zt2, phi_t2, Zw1, Zw2, Zw3, Zw4]

with bogie 1 and wheelsets 1–2 at the front. Pitch is positive nose-down, i.e. a positive
``phi`` lowers points ahead of the centre.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from railviz._validation import MAX_VEHICLES, check_integer, check_positive
from railviz.parameters import check_fields, quantity

__all__ = ["Vehicle", "Train", "STANDARD_GRAVITY"]

#: Standard acceleration of gravity [m/s^2].
STANDARD_GRAVITY = 9.81

@dataclass(frozen=True)
class Vehicle:
    """A rail vehicle on two two-axle bogies, 10 degrees of freedom (paper, Fig. 1).

    All values are for the whole vehicle, as in the paper's Tables 1 and 3; the part the
    modelled rail carries is set by ``rail_share``.

    Parameters
    ----------
    name : str
        Label used in summaries and tables.
    car_body_mass : float
        Car body mass ``M_c`` [kg].
    car_body_pitch_inertia : float
        Car body pitch moment of inertia ``J_c`` [kg m^2].
    bogie_mass : float
        Mass of one bogie frame ``M_t`` [kg].
    bogie_pitch_inertia : float
        Pitch moment of inertia of one bogie ``J_t`` [kg m^2].
    wheelset_mass : float
        Mass of one wheelset ``M_w`` [kg].
    primary_stiffness : float
        Primary suspension stiffness between a bogie and one wheelset ``K_s1`` [N/m].
    primary_damping : float
        Primary suspension damping per wheelset ``C_s1`` [N s/m].
    secondary_stiffness : float
        Secondary suspension stiffness between the body and one bogie ``K_s2`` [N/m].
    secondary_damping : float
        Secondary suspension damping per bogie ``C_s2`` [N s/m].
    half_bogie_spacing : float
        Half the distance between bogie centres ``l_c`` [m].
    half_wheelbase : float
        Half the bogie wheelbase ``l_t`` [m].
    wheel_radius : float
        Rolling radius of the wheels ``r`` [m] (enters the Hertz constant, eq. 26, and the
        period of a wheel flat).
    length : float, optional
        Overall length of the vehicle [m]; the default spacing of vehicles in a train. Defaults to
        the wheel span plus 2.5 m of overhang at each end.
    rail_share : float, optional
        Share of the vehicle carried by the modelled rail, in (0, 1] [-]. It scales masses,
        inertias, stiffnesses and dampings alike, so natural frequencies do not change. The
        default 0.5 puts half the vehicle on the one modelled rail (docs/paper-corrections.md).
    source : str, optional
        Where the values come from.
    """

    name: str
    car_body_mass: float = quantity("kg", "M_c", "car body mass", low=0.0, low_inclusive=False)
    car_body_pitch_inertia: float = quantity("kg m^2", "J_c", "car body pitch inertia", low=0.0,
                                             low_inclusive=False)
    bogie_mass: float = quantity("kg", "M_t", "bogie mass", low=0.0, low_inclusive=False)
    bogie_pitch_inertia: float = quantity("kg m^2", "J_t", "bogie pitch inertia", low=0.0,
                                          low_inclusive=False)
    wheelset_mass: float = quantity("kg", "M_w", "wheelset mass", low=0.0, low_inclusive=False)
    primary_stiffness: float = quantity("N/m", "K_s1", "primary suspension stiffness", low=0.0,
                                        low_inclusive=False)
    primary_damping: float = quantity("N s/m", "C_s1", "primary suspension damping", low=0.0)
    secondary_stiffness: float = quantity("N/m", "K_s2", "secondary suspension stiffness",
                                          low=0.0, low_inclusive=False)
    secondary_damping: float = quantity("N s/m", "C_s2", "secondary suspension damping", low=0.0)
    half_bogie_spacing: float = quantity("m", "l_c", "half bogie spacing", low=0.0,
                                         low_inclusive=False)
    half_wheelbase: float = quantity("m", "l_t", "half wheelbase", low=0.0, low_inclusive=False)
    wheel_radius: float = quantity("m", "r", "wheel radius", low=0.0, low_inclusive=False)
    length: float | None = quantity("m", "", "vehicle length", low=0.0, low_inclusive=False,
                                    optional=True, default=None)
    rail_share: float = quantity("-", "", "share on the modelled rail", low=0.0, high=1.0,
                                 low_inclusive=False, default=0.5)
    source: str = field(default="", compare=False)

    def __post_init__(self):
        check_fields(self)
        if self.half_wheelbase >= self.half_bogie_spacing:
            raise ValueError(
                "half_wheelbase must be < half_bogie_spacing "
                f"({self.half_bogie_spacing!r} m) so the bogies do not overlap, "
                f"got {self.half_wheelbase!r} [m]"
            )
        if self.length is None:
            object.__setattr__(self, "length", self.wheel_span + 5.0)
        elif self.length < self.wheel_span:
            raise ValueError(
                f"length must be >= the wheel span {self.wheel_span:g} m [m], got {self.length!r}"
            )

    n_dof = 10
    n_wheels = 4

    @property
    def wheel_span(self) -> float:
        """Distance from the first to the last wheelset, ``2 (l_c + l_t)`` [m]."""
        return 2.0 * (self.half_bogie_spacing + self.half_wheelbase)

    @property
    def wheel_offsets(self) -> np.ndarray:
        """Wheel positions relative to the car-body centre, front first [m], shape (4,)."""
        lc, lt = self.half_bogie_spacing, self.half_wheelbase
        return np.array([lc + lt, lc - lt, -lc + lt, -lc - lt])

    @property
    def total_mass(self) -> float:
        """Whole-vehicle mass ``M_c + 2 M_t + 4 M_w`` [kg] (the paper's ``M_v``)."""
        return self.car_body_mass + 2.0 * self.bogie_mass + 4.0 * self.wheelset_mass

    def static_wheel_loads(self, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
        """Static wheel–rail forces on the modelled rail [N], shape (4,).

        The vehicle is statically determinate (body on two bogies, each bogie on two
        wheelsets), so each wheel carries ``share * g (M_c/4 + M_t/2 + M_w)``, i.e.
        ``g (M_c/8 + M_t/4 + M_w/2)`` with the default share of one half.

        Parameters
        ----------
        gravity : float, optional
            Acceleration of gravity [m/s^2].
        """
        gravity = check_positive("gravity", gravity, "m/s^2")
        per_wheel = self.rail_share * gravity * (
            self.car_body_mass / 4.0 + self.bogie_mass / 2.0 + self.wheelset_mass
        )
        return np.full(4, per_wheel)

    def replace(self, **changes) -> "Vehicle":
        """Return a copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Train:
    """Vehicles in a row on the same rail, each with its own 10 degrees of freedom.

    Couplers carry no vertical load, so in this vertical model the vehicles interact only
    through the track.

    Parameters
    ----------
    vehicles : tuple of Vehicle
        The vehicles, front first.
    spacing : tuple of float
        Distance between the centres of consecutive vehicles [m], ``len(vehicles) - 1`` values.
        Each must exceed half the sum of the two vehicles' wheel spans, so the last wheel of
        one vehicle stays ahead of the first wheel of the next.
    """

    vehicles: tuple
    spacing: tuple = ()

    def __post_init__(self):
        if isinstance(self.vehicles, Vehicle):
            raise ValueError("vehicles must be a sequence of Vehicle, got a single Vehicle "
                             "(use Train.of(vehicle, n) or Train(vehicles=(vehicle,)))")
        try:
            vehicles = tuple(self.vehicles)
        except TypeError:
            raise ValueError(f"vehicles must be a sequence of Vehicle, got {self.vehicles!r}") from None
        if not vehicles:
            raise ValueError("vehicles must hold at least one Vehicle, got an empty sequence")
        if len(vehicles) > MAX_VEHICLES:  # each adds a coupled contact problem every step
            raise ValueError(f"vehicles must hold at most {MAX_VEHICLES} vehicles, "
                             f"got {len(vehicles)}")
        for i, v in enumerate(vehicles):
            if not isinstance(v, Vehicle):
                raise ValueError(f"vehicles[{i}] must be a Vehicle, got {type(v).__name__}")
        raw = (self.spacing,) if isinstance(self.spacing, (int, float)) else self.spacing
        try:
            spacing = tuple(check_positive(f"spacing[{i}]", s, "m") for i, s in enumerate(raw))
        except TypeError:
            raise ValueError(f"spacing must be a sequence of distances [m], got {self.spacing!r}") from None
        if len(spacing) != len(vehicles) - 1:
            raise ValueError(
                f"spacing must have len(vehicles) - 1 = {len(vehicles) - 1} values [m], "
                f"got {len(spacing)}"
            )
        for i, s in enumerate(spacing):
            front, back = vehicles[i], vehicles[i + 1]
            least = 0.5 * (front.wheel_span + back.wheel_span)
            if s <= least:
                raise ValueError(
                    f"spacing[{i}] must be > {least:g} m so the wheels of vehicles {i} and "
                    f"{i + 1} do not overlap [m], got {s!r}"
                )
        object.__setattr__(self, "vehicles", vehicles)
        object.__setattr__(self, "spacing", spacing)

    @classmethod
    def of(cls, vehicle: Vehicle, n: int, spacing: float | None = None) -> "Train":
        """A train of ``n`` identical vehicles, centres ``spacing`` apart (default: its length) [m]."""
        n = check_integer("n_vehicles", n, 1, MAX_VEHICLES)
        s = vehicle.length if spacing is None else spacing
        return cls(vehicles=(vehicle,) * n, spacing=(s,) * (n - 1))

    @property
    def n_vehicles(self) -> int:
        """Number of vehicles."""
        return len(self.vehicles)

    @property
    def n_wheels(self) -> int:
        """Number of wheels on the modelled rail (four per vehicle)."""
        return 4 * len(self.vehicles)

    @property
    def n_dof(self) -> int:
        """Number of vehicle degrees of freedom (ten per vehicle)."""
        return 10 * len(self.vehicles)

    @property
    def centre_offsets(self) -> np.ndarray:
        """Positions of the vehicle centres relative to the first vehicle's centre [m]."""
        return -np.concatenate([[0.0], np.cumsum(self.spacing)])

    @property
    def wheel_offsets(self) -> np.ndarray:
        """Wheel positions relative to the first vehicle's centre, front first [m]."""
        return np.concatenate(
            [c + v.wheel_offsets for c, v in zip(self.centre_offsets, self.vehicles)]
        )

    @property
    def wheel_span(self) -> float:
        """Distance from the first to the last wheel of the train [m]."""
        offs = self.wheel_offsets
        return float(offs[0] - offs[-1])

    @property
    def name(self) -> str:
        """Label such as ``"3 x ETR500"``."""
        names = [v.name for v in self.vehicles]
        if len(set(names)) == 1:
            return names[0] if len(names) == 1 else f"{len(names)} x {names[0]}"
        return " + ".join(names)

    def static_wheel_loads(self, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
        """Static wheel loads on the modelled rail for all wheels, front first [N]."""
        return np.concatenate([v.static_wheel_loads(gravity) for v in self.vehicles])


def as_train(vehicle_or_train) -> Train:
    """Return a :class:`Train`; a single :class:`Vehicle` becomes a train of one."""
    if isinstance(vehicle_or_train, Train):
        return vehicle_or_train
    if isinstance(vehicle_or_train, Vehicle):
        return Train(vehicles=(vehicle_or_train,))
    raise ValueError(
        f"vehicle must be a Vehicle or a Train, got {type(vehicle_or_train).__name__}"
    )
