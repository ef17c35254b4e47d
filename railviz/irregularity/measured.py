"""Measured or user-given vertical profile, linearly interpolated between points."""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from railviz._files import atomic_write_text
from railviz._validation import check_array_finite
from railviz._warnings import warn

from .base import Irregularity, evaluation_points, plain

__all__ = ["MeasuredProfile"]


def file_sha256(path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_OUTSIDE_CHOICES = ("error", "zero")


@dataclass(frozen=True, eq=False, init=False)
class MeasuredProfile(Irregularity):
    """Measured or user-given vertical profile, linearly interpolated between points.

    Parameters
    ----------
    chainage : array_like
        Positions along the track [m], strictly increasing, at least 2, finite.
    deviation : array_like
        Vertical deviation of the rail top at those positions [m], positive downward (a dip
        is positive), same length as ``chainage``, finite. Stored as :attr:`values`.
    outside : {"error", "zero"}
        What a wheel sees outside ``[chainage[0], chainage[-1]]``: ``"error"`` (default)
        raises a :class:`ValueError` naming the wheel, the position and the range, because a
        profile that does not cover the run is almost always a set-up mistake; ``"zero"``
        pads with zero deviation (a perfect track beyond the measured stretch).
    source : str
        Where the data came from (a file name, a survey id); shown by :meth:`describe`.
    values : array_like, optional
        Keyword alias of ``deviation`` (the attribute's name), so that
        :func:`dataclasses.replace` works.

    Notes
    -----
    Values are used as given: no mean or trend is removed, no filtering is applied. A
    deviation larger than 50 mm in magnitude triggers a :class:`RailvizWarning` (millimetres
    given where metres are expected?).

    References
    ----------
    .. [1] EN 13848-1, Railway applications - Track - Track geometry quality - Part 1:
       Characterisation of track geometry (longitudinal level).
    """

    chainage: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    outside: str = "error"
    source: str = ""
    # (absolute path, SHA-256) of the file the profile was read from, for the plain-data form.
    _file: tuple | None = field(default=None, init=False, repr=False, compare=False)

    kind: ClassVar[str] = "profile"

    def __init__(
        self, chainage, deviation=None, *, outside: str = "error", source: str = "", values=None
    ):
        # ``values`` is the stored name of ``deviation``; accepting it lets
        # ``dataclasses.replace(profile, outside="zero")`` work.
        if deviation is None and values is None:
            raise ValueError("deviation must be given [m] (one value per chainage point)")
        if deviation is not None and values is not None:
            raise ValueError("give deviation or values (the same thing), not both")
        deviation = values if deviation is None else deviation
        x = check_array_finite("chainage", chainage, "m")
        z = check_array_finite("deviation", deviation, "m")
        if x.ndim != 1:
            raise ValueError(f"chainage must be one-dimensional [m], got shape {x.shape}")
        if z.shape != x.shape:
            raise ValueError(
                f"deviation must have the same shape as chainage {x.shape} [m], got {z.shape}"
            )
        if x.size < 2:
            raise ValueError(f"chainage must have at least 2 points [m], got {x.size}")
        steps = np.diff(x)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise ValueError(
                f"chainage must be strictly increasing [m], got {x[i + 1]!r} after {x[i]!r} "
                f"(points {i} and {i + 1})"
            )
        if outside not in _OUTSIDE_CHOICES:
            raise ValueError(f"outside must be one of {_OUTSIDE_CHOICES}, got {outside!r}")
        if not isinstance(source, str):
            raise ValueError(f"source must be a string, got {source!r}")
        peak = float(np.max(np.abs(z)))
        if peak > 0.05:
            warn(
                f"measured profile deviation reaches {peak!r} m; deviations are expected in "
                "metres (a few mm = a few 1e-3 m)",
                stacklevel=2,
            )
        x = x.copy()
        z = z.copy()
        x.setflags(write=False)
        z.setflags(write=False)
        object.__setattr__(self, "chainage", x)
        object.__setattr__(self, "values", z)
        object.__setattr__(self, "outside", outside)
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "_file", None)

    def __eq__(self, other):
        if not isinstance(other, MeasuredProfile):
            return NotImplemented
        return (
            self.outside == other.outside
            and self.source == other.source
            and np.array_equal(self.chainage, other.chainage)
            and np.array_equal(self.values, other.values)
        )

    def __hash__(self):
        return hash((self.chainage.tobytes(), self.values.tobytes(), self.outside, self.source))

    def __repr__(self):
        return (
            f"MeasuredProfile(<{self.chainage.size} points, chainage {self.chainage[0]:g} to "
            f"{self.chainage[-1]:g} m>, outside={self.outside!r}, source={self.source!r})"
        )

    @classmethod
    def from_csv(cls, path, *, outside: str = "error") -> "MeasuredProfile":
        """Read a profile from a two-column text file.

        Columns: chainage [m], vertical deviation [m] (positive downward), separated by a
        comma (a semicolon, tab or spaces are accepted too). One header line is optional;
        blank lines and lines starting with ``#`` are skipped.

        Parameters
        ----------
        path : str or path-like
            File to read.
        outside : {"error", "zero"}
            See :class:`MeasuredProfile`.

        Raises
        ------
        ValueError
            Naming the file, the line and the problem (column count, a value that is not a
            number or not finite, chainage not increasing, fewer than 2 points).
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not a UTF-8 text file ({exc})") from None
        rows: list[tuple[float, float]] = []
        first_content = True
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            for sep in (";", ",", "\t"):
                if sep in line:
                    fields = [f.strip() for f in line.split(sep)]
                    break
            else:
                fields = line.split()
            if len(fields) != 2:
                raise ValueError(
                    f"{path}, line {lineno}: expected 2 columns (chainage [m], deviation [m]), "
                    f"got {len(fields)}: {raw!r}"
                )
            try:
                xv, zv = float(fields[0]), float(fields[1])
            except ValueError:
                if first_content:
                    # The first content line may be a header such as "chainage_m,deviation_m".
                    first_content = False
                    continue
                raise ValueError(
                    f"{path}, line {lineno}: chainage and deviation must be numbers [m], "
                    f"got {raw!r}"
                ) from None
            first_content = False
            if not (math.isfinite(xv) and math.isfinite(zv)):
                raise ValueError(f"{path}, line {lineno}: values must be finite, got {raw!r}")
            if rows and xv <= rows[-1][0]:
                raise ValueError(
                    f"{path}, line {lineno}: chainage must be strictly increasing, got "
                    f"{xv!r} after {rows[-1][0]!r}"
                )
            rows.append((xv, zv))
        if len(rows) < 2:
            raise ValueError(f"{path}: need at least 2 data lines, found {len(rows)}")
        data = np.array(rows)
        profile = cls(data[:, 0], data[:, 1], outside=outside, source=str(path))
        object.__setattr__(profile, "_file", (os.path.abspath(path), file_sha256(path)))
        return profile

    # -- plain data ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form.

        A profile read by :meth:`from_csv` is written as a reference to its file,
        ``{"kind": "profile", "path": ABSOLUTE_PATH, "sha256": HEX}`` (plus ``outside`` when it
        is not ``"error"``), so a study stores the file's name and its content's hash, not the
        data; any other profile carries its points, ``{"kind": "measured_profile",
        "chainage": [...], "deviation": [...], "outside": ..., "source": ...}``.
        """
        if self._file is not None:
            out = {"kind": "profile", "path": self._file[0], "sha256": self._file[1]}
            if self.outside != "error":
                out["outside"] = self.outside
            return out
        return {"kind": "measured_profile", "chainage": plain(self.chainage),
                "deviation": plain(self.values), "outside": self.outside,
                "source": self.source}

    @classmethod
    def _from_fields(cls, fields: dict) -> "MeasuredProfile":
        if "path" in fields:
            return cls._from_file_fields(fields)
        valid = ("chainage", "deviation", "outside", "source")
        unknown = [k for k in fields if k not in valid]
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r} in measured_profile irregularity "
                             f"(valid keys: {', '.join(valid)}; or 'path' for a file)")
        for key in ("chainage", "deviation"):
            if key not in fields:
                raise ValueError(f"measured_profile irregularity is missing key {key!r}")
        return cls(fields["chainage"], fields["deviation"],
                   outside=fields.get("outside", "error"), source=fields.get("source", ""))

    @classmethod
    def _from_file_fields(cls, fields: dict) -> "MeasuredProfile":
        valid = ("path", "sha256", "outside")
        unknown = [k for k in fields if k not in valid]
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r} in profile irregularity "
                             f"(valid keys: {', '.join(valid)})")
        path = fields["path"]
        if not isinstance(path, str) or not path:
            raise ValueError(f"path of the profile must be a non-empty string, got {path!r}")
        if not os.path.isfile(path):
            raise ValueError(f"path must name an existing profile file, got {path!r}")
        profile = cls.from_csv(path, outside=fields.get("outside", "error"))
        expected = fields.get("sha256") or ""
        if expected and expected != profile._file[1]:
            raise ValueError(
                f"profile file {path} has changed since it was recorded (sha256 "
                f"{profile._file[1][:12]}..., recorded {str(expected)[:12]}...): restore it or "
                "give the profile again without its sha256"
            )
        return profile

    @property
    def shortest_wavelength(self) -> float:
        """Twice the smallest chainage step [m]: the shortest wave the points can carry."""
        return float(2.0 * np.min(np.diff(self.chainage)))

    def to_csv(self, path) -> None:
        """Write the profile as ``chainage_m,deviation_m`` lines (full float precision)."""
        lines = ["chainage_m,deviation_m"]
        lines += [f"{x!r},{z!r}" for x, z in zip(self.chainage.tolist(), self.values.tolist())]
        atomic_write_text(path, "\n".join(lines) + "\n")

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] at ``position``, linear interpolation between the measured points."""
        pos, _, wheel = evaluation_points(position, travelled, wheel_index)
        lo, hi = self.chainage[0], self.chainage[-1]
        if pos.size:
            outside = (pos < lo) | (pos > hi)
            if np.any(outside):
                if self.outside == "error":
                    bad = float(pos[outside].ravel()[0])
                    raise ValueError(
                        f"wheel {wheel} leaves the measured profile: position {bad!r} m is "
                        f"outside its chainage range [{lo:g}, {hi:g}] m (extend the profile or "
                        "use outside='zero')"
                    )
        return np.interp(pos, self.chainage, self.values, left=0.0, right=0.0)

    def describe(self) -> str:
        origin = f" from {Path(self.source).name}" if self.source else ""
        return (
            f"measured profile{origin}, {self.chainage.size} points, chainage "
            f"{self.chainage[0]:g}-{self.chainage[-1]:g} m"
        )


# The inline form of a profile (its points) is a kind of its own in the plain data.
Irregularity.register_kind("measured_profile", MeasuredProfile)
