"""Track receptance, decay rate and named resonances: the frequency-domain view of the track.

The track is the same model the time domain integrates: the modal rail of
:func:`railviz.rail.rail_modes` (Euler or Timoshenko, ``K`` modes) on discrete pads
(``K_p, C_p``), sleepers (``M_s``), ballast (``K_b, C_b``) and ballast masses (``M_b``) with shear
coupling (``K_w, C_w``) on the subgrade (``K_f, C_f``). At circular frequency ``omega`` the rail's
modal equations are ``(omega_k^2 - omega^2) q_k = Y_k(x_F) - sum_i Y_k(x_i) F_i`` and each support
answers its rail-seat displacement ``w = Phi q`` with the force ``F = S(omega) w``, ``S`` the
supports' dynamic stiffness (diagonal without ballast shear, otherwise ``sigma I - c^2 B^-1`` with
``B`` the tridiagonal ballast chain). Eliminating the modes leaves one ``N x N`` complex system per
frequency on the rail-seat displacements, ``(I + H S) w = g`` with the free rail's receptance
between the sleepers ``H = Phi diag(1 / (omega_k^2 - omega^2)) Phi^T``; it is solved directly for
all frequencies at once. Nothing is fitted or truncated beyond the model's own ``K`` modes, so the
receptance is exact for the model (the tests check it against a dense solve of the full track,
against closed forms and against the time domain).

The rail itself has no damping in this model: a rail mode with a node at every sleeper (the
pinned–pinned mode of a track whose length is a whole number of sleeper bays) is undamped, and
the mid-span receptance has a true pole at its frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from railviz._validation import MAX_MODES, check_array_finite, check_in_range, check_integer
from railviz.rail import RailModes, rail_modes, timoshenko_frequencies
from railviz.track import Track

__all__ = [
    "Receptance",
    "DecayRate",
    "receptance",
    "decay_rate",
    "track_position",
    "resonances",
    "third_octave_bands",
    "band_frequencies",
    "decay_rate_summation",
    "modal_response",
    "RESONANCE_LABELS",
    "DECAY_DISTANCES",
]

#: What each key of :func:`resonances` is called in words.
RESONANCE_LABELS = {
    "track_on_subgrade": "whole track and ballast on the subgrade",
    "track_on_ballast": "whole track on the ballast",
    "rail_on_pads": "rail on the pads",
    "pinned_pinned": "pinned-pinned (rail bending between sleepers)",
}

#: Default distances of the decay-rate positions from the excitation point, in sleeper
#: spacings: close together near the excitation and sparser farther away, the pattern of the
#: EN 15461 field measurement (positions that do not fit on the modelled rail are dropped).
DECAY_DISTANCES = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 16.0,
                   20.0, 24.0, 30.0, 36.0, 42.0, 48.0, 54.0, 66.0)

#: Most frequencies solved together, and the budget of complex N x N entries per batch
#: (about 32 MB), which bounds the working memory for long tracks.
_CHUNK = 64
_BATCH_ENTRIES = 2_000_000


# --------------------------------------------------------------------------------------------
# result objects
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Receptance:
    """A point or transfer receptance of the track over frequency.

    Returned by :func:`receptance`; :meth:`to_dataframe` gives it as a tidy table.

    Attributes
    ----------
    frequency : ndarray, shape (n,)
        Frequency ``f`` [Hz].
    value : ndarray of complex, shape (n,)
        Receptance ``alpha = Z_r(x_response) / F(x_force)`` [m/N], displacement downward per
        downward force (``e^{i omega t}`` convention: a lagging response has a negative phase).
    force_position, response_position : float
        Where the force acts and where the rail displacement is read [m].
    rail_model : str
        ``"euler"`` or ``"timoshenko"``.
    n_modes : int
        Rail modes used.
    track : str
        Name of the track.
    """

    frequency: np.ndarray
    value: np.ndarray
    force_position: float
    response_position: float
    rail_model: str
    n_modes: int
    track: str = field(default="", compare=False)

    @property
    def is_point(self) -> bool:
        """True for a point receptance (response read where the force acts)."""
        return self.force_position == self.response_position

    @property
    def magnitude(self) -> np.ndarray:
        """``|alpha|`` [m/N]."""
        return np.abs(self.value)

    @property
    def phase(self) -> np.ndarray:
        """Phase of ``alpha`` in (-pi, pi] [rad]; 0 at the static limit."""
        return np.angle(self.value)

    @property
    def mobility(self) -> np.ndarray:
        """Mobility ``i omega alpha`` [m/(N s)]."""
        return 2j * np.pi * self.frequency * self.value

    @property
    def accelerance(self) -> np.ndarray:
        """Accelerance ``-omega^2 alpha`` [m/(N s^2)]."""
        return -((2.0 * np.pi * self.frequency) ** 2) * self.value

    def to_dataframe(self):
        """Tidy table: one row per frequency, units in the column names.

        Columns ``frequency_Hz``, ``receptance_real_m_N``, ``receptance_imag_m_N``,
        ``receptance_magnitude_m_N``, ``receptance_phase_rad``, ``force_position_m``,
        ``response_position_m``, ``rail_model``.
        """
        import pandas as pd  # only for a table: `import railviz` does not load pandas

        n = len(self.frequency)
        return pd.DataFrame({
            "frequency_Hz": self.frequency,
            "receptance_real_m_N": self.value.real,
            "receptance_imag_m_N": self.value.imag,
            "receptance_magnitude_m_N": self.magnitude,
            "receptance_phase_rad": self.phase,
            "force_position_m": np.full(n, self.force_position),
            "response_position_m": np.full(n, self.response_position),
            "rail_model": [self.rail_model] * n,
        })


@dataclass(frozen=True)
class DecayRate:
    """Track decay rate by one-third-octave band (the EN 15461 summation).

    Attributes
    ----------
    band_centre : ndarray, shape (n_bands,)
        Nominal band centre frequency [Hz] (exact centres ``1000 * 10^(n/10)`` were used).
    decay_rate : ndarray, shape (n_bands,)
        ``DR = 10 log10(e) / sum_n (|A(x_n)|^2 / |A(x_0)|^2) dx_n`` [dB/m].
    lower_limit : float
        Smallest decay rate the positions can show, ``10 log10(e) / sum_n dx_n`` [dB/m]:
        bands near it decay less than the positions span and are not resolved.
    positions : ndarray
        Response positions ``x_n`` along the rail [m]; ``x_0`` is the excitation point.
    band_frequencies : ndarray, shape (n_bands, points_per_band)
        Frequencies at which the receptances were averaged in each band [Hz].
    rail_model : str
        ``"euler"`` or ``"timoshenko"``.
    track : str
        Name of the track.
    """

    band_centre: np.ndarray
    decay_rate: np.ndarray
    lower_limit: float
    positions: np.ndarray
    band_frequencies: np.ndarray
    rail_model: str
    track: str = field(default="", compare=False)

    def to_dataframe(self):
        """Tidy table: ``band_centre_Hz``, ``decay_rate_dB_m``, ``lower_limit_dB_m``,
        ``rail_model``."""
        import pandas as pd  # only for a table: `import railviz` does not load pandas

        n = len(self.band_centre)
        return pd.DataFrame({
            "band_centre_Hz": self.band_centre,
            "decay_rate_dB_m": self.decay_rate,
            "lower_limit_dB_m": np.full(n, self.lower_limit),
            "rail_model": [self.rail_model] * n,
        })


# --------------------------------------------------------------------------------------------
# positions and bands
# --------------------------------------------------------------------------------------------
def track_position(track: Track, position) -> float:
    """Position along the rail [m] of a named point, or a number checked to lie on the rail.

    Parameters
    ----------
    track : Track
    position : {"midspan", "sleeper"} or float
        ``"sleeper"``: over the sleeper nearest the middle of the track
        (:attr:`Track.central_sleeper`); ``"midspan"``: half-way between that sleeper and its
        neighbour towards the middle (the next one on if the sleeper is exactly in the middle);
        a number: that position [m], in ``(0, l)``.

    Returns
    -------
    float
        Position [m].
    """
    if isinstance(position, str):
        key = position.strip().lower().replace("-", "").replace("_", "")
        xs = track.sleeper_positions
        i = track.central_sleeper
        if key == "sleeper":
            return float(xs[i])
        if key == "midspan":
            centre = 0.5 * track.length
            j = i + 1 if (centre >= xs[i] - 1e-9 and i + 1 < len(xs)) else i - 1
            return float(0.5 * (xs[i] + xs[j]))
        raise ValueError(f"position must be 'midspan', 'sleeper' or a number [m], got {position!r}")
    return check_in_range("position", position, 0.0, track.length, "m",
                          low_inclusive=False, high_inclusive=False)


def third_octave_bands(fmin: float = 100.0, fmax: float = 5000.0) -> tuple[np.ndarray, np.ndarray]:
    """One-third-octave bands (base 10) whose nominal centres lie in ``[fmin, fmax]``.

    Parameters
    ----------
    fmin, fmax : float
        Range of band centres [Hz].

    Returns
    -------
    nominal, exact : ndarray
        Nominal centres (the preferred numbers 100, 125, 160, ...) and the exact centres
        ``1000 * 10^(n/10)`` [Hz]; band edges are ``exact * 10^(+-1/20)``.
    """
    fmin = check_in_range("fmin", fmin, 1.0, 1e5, "Hz")
    fmax = check_in_range("fmax", fmax, fmin, 1e5, "Hz")
    # Nominal and exact centres differ by up to 1.2 % (0.05 in 10 log10): judge by nominal.
    n = np.arange(math.ceil(10 * math.log10(fmin / 1000.0) - 0.06),
                  math.floor(10 * math.log10(fmax / 1000.0) + 0.06) + 1)
    exact = 1000.0 * 10.0 ** (n / 10.0)
    preferred = np.array([1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0])
    decade = np.floor(np.log10(exact) + 1e-9)
    mantissa = exact / 10.0 ** decade
    nominal = preferred[np.argmin(np.abs(mantissa[:, None] - preferred[None, :]), axis=1)]
    return nominal * 10.0 ** decade, exact


def band_frequencies(exact_centres, points_per_band: int) -> np.ndarray:
    """Frequencies at the centres of ``points_per_band`` equal log-slices of each band [Hz].

    Parameters
    ----------
    exact_centres : array_like
        Exact one-third-octave centres [Hz] (:func:`third_octave_bands`).
    points_per_band : int
        Frequencies per band [-].

    Returns
    -------
    ndarray, shape (n_bands, points_per_band)
    """
    u = (np.arange(points_per_band) + 0.5) / points_per_band - 0.5
    return np.asarray(exact_centres, dtype=float)[:, None] * 10.0 ** (u[None, :] / 10.0)


def decay_rate_summation(distances, squared_magnitude) -> np.ndarray:
    """The EN 15461 decay-rate summation [dB/m].

    ``DR = 10 log10(e) / sum_n (|A(x_n)|^2 / |A(x_0)|^2) dx_n`` with
    ``dx_n = (x_{n+1} - x_{n-1}) / 2``, ``dx_0 = (x_1 - x_0) / 2`` and
    ``dx_N = (x_N - x_{N-1}) / 2``.

    Parameters
    ----------
    distances : array_like, shape (n_positions,)
        Distances ``|x_n - x_0|`` from the excitation point, increasing from 0 [m].
    squared_magnitude : array_like, shape (..., n_positions)
        Band-averaged ``|A(x_n)|^2`` (any FRF: receptance, mobility or accelerance) [any].

    Returns
    -------
    ndarray, shape (...)
        Decay rate [dB/m].
    """
    d = np.asarray(distances, dtype=float)
    a2 = np.asarray(squared_magnitude, dtype=float)
    dx = np.empty_like(d)
    dx[1:-1] = 0.5 * (d[2:] - d[:-2])
    dx[0] = 0.5 * (d[1] - d[0])
    dx[-1] = 0.5 * (d[-1] - d[-2])
    return 10.0 * math.log10(math.e) / ((a2 / a2[..., :1]) @ dx)


# --------------------------------------------------------------------------------------------
# the solve
# --------------------------------------------------------------------------------------------
def _check_frequency(frequency) -> np.ndarray:
    f = check_array_finite("frequency", np.atleast_1d(np.asarray(frequency, dtype=float)), "Hz")
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"frequency must be a non-empty 1-D array [Hz], got shape {f.shape}")
    if np.any(f < 0.0) or np.any(f > 1e5):
        bad = float(f[(f < 0.0) | (f > 1e5)][0])
        raise ValueError(f"frequency must be in [0, 1e5] [Hz], got {bad!r}")
    return f


def _resolve(track: Track, rail_model, n_modes) -> tuple[Track, RailModes]:
    if not isinstance(track, Track):
        raise ValueError(f"track must be a Track, got {type(track).__name__}")
    if rail_model is not None:
        track = track.replace(rail_model=rail_model)
    if n_modes is not None:
        track = track.replace(mode_count=check_integer("n_modes", n_modes, 1, MAX_MODES))
    return track, rail_modes(track)


#: Relative gap ``|omega_k^2 - omega^2| / omega_k^2`` below which a frequency is solved with
#: that mode kept as an unknown (see :func:`_near_mode_solve`).
_NEAR_MODE = 1e-6


def _modal_gap(modes: RailModes, omega: np.ndarray) -> np.ndarray:
    """``omega_k^2 - omega^2`` [1/s^2], shape (F, K)."""
    return modes.angular_frequency[None, :] ** 2 - omega[:, None] ** 2


def _ballast_chain_basis(track: Track) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvectors ``Q`` and eigenvalues ``lambda`` of the ballast shear chain's pattern.

    The chain couples neighbouring ballast masses like springs (``2`` inside, ``1`` at the ends
    on the diagonal, ``-1`` beside it): a Neumann chain Laplacian ``L = Q diag(lambda) Q^T``.
    Every sleeper support is alike, so ``Q`` also diagonalises the supports' dynamic stiffness.
    """
    n = track.n_sleepers
    lap = np.diag(np.full(n, 2.0)) - np.eye(n, k=1) - np.eye(n, k=-1)
    lap[0, 0] = lap[-1, -1] = 1.0
    lam, q = np.linalg.eigh(lap)
    return q, lam


def _support_stiffness(track: Track, omega: np.ndarray, chain_eigenvalues) -> np.ndarray:
    """Dynamic stiffness of the supports in the chain basis, shape (F, N) [N/m].

    One support: pad ``k_p = K_p + i omega C_p`` on the sleeper ``M_s``, ballast
    ``k_b = K_b + i omega C_b`` to the ballast mass ``M_b``, subgrade ``k_f`` to the ground, and
    ``k_w = K_w + i omega C_w`` shear to the neighbours. Eliminating sleeper and ballast masses
    gives ``S = sigma I - c^2 B^-1`` with ``B = beta I + k_w L``; in the basis of ``L``'s
    eigenvectors its eigenvalues are ``sigma - c^2 / (beta + k_w lambda_j)``.
    """
    iw = 1j * omega
    kp = track.rail_pad_stiffness + iw * track.rail_pad_damping
    kb = track.ballast_stiffness + iw * track.ballast_damping
    a_s = kp + kb - omega**2 * track.sleeper_mass
    sigma = kp * (kb - omega**2 * track.sleeper_mass) / a_s
    if track.two_layer:
        return np.broadcast_to(sigma[:, None], (len(omega), len(chain_eigenvalues)))
    kf = track.subgrade_stiffness + iw * track.subgrade_damping
    kw = track.ballast_shear_stiffness + iw * track.ballast_shear_damping
    beta = kb + kf - omega**2 * track.ballast_mass - kb**2 / a_s
    c2 = (kb * kp / a_s) ** 2
    return sigma[:, None] - c2[:, None] / (beta[:, None] + kw[:, None] * chain_eigenvalues[None, :])


def _alias_groups(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group the columns of ``phi`` that are equal up to sign.

    On an even sleeper grid the sines of different wavenumbers take the same values at the
    sleepers (aliasing: on the paper's layout mode ``k`` and ``2 (N - 1) - k`` do), and modes
    with a node at every sleeper give zero columns. ``H = Phi diag(d) Phi^T`` then needs one
    column per group, with the group's ``d`` summed: the same matrix at half the cost.

    Returns the representative column of each group, shape (N, G), and the group of each
    mode, shape (K,) (-1 for a zero column).
    """
    scale = float(np.abs(phi).max()) or 1.0
    tol = 1e-10 * scale
    reps = np.empty_like(phi)
    count = 0
    group = np.full(phi.shape[1], -1)
    for k in range(phi.shape[1]):
        col = phi[:, k]
        nz = np.flatnonzero(np.abs(col) > tol)
        if nz.size == 0:
            continue
        col = col * np.sign(col[nz[0]])
        if count:
            diff = np.abs(reps[:, :count] - col[:, None]).max(axis=0)
            j = int(np.argmin(diff))
            if diff[j] <= tol:
                group[k] = j
                continue
        reps[:, count] = col
        group[k] = count
        count += 1
    return reps[:, :count].copy(), group


def modal_response(track: Track, modes: RailModes, frequency: np.ndarray,
                   force_position: float) -> np.ndarray:
    """Modal amplitudes of the rail under a unit harmonic force at ``force_position``.

    Parameters
    ----------
    track : Track
        Supports and sleeper layout.
    modes : RailModes
        The rail's modes (e.g. ``rail_modes(track)``).
    frequency : ndarray, shape (F,)
        Frequencies [Hz].
    force_position : float
        Where the unit force acts [m].

    Returns
    -------
    ndarray of complex, shape (F, K)
        ``q_k`` per newton [sqrt(kg) m / N]; the rail displacement at ``x`` is
        ``q @ modes.shapes(x).T`` [m/N].
    """
    omega = 2.0 * np.pi * np.asarray(frequency, dtype=float)
    basis, lam = _ballast_chain_basis(track)
    # Mode shapes at the sleepers in the chain basis: there the supports are uncoupled.
    phi = basis.T @ modes.shapes(track.sleeper_positions)                 # (N, K)
    y_force = modes.shapes([force_position])[0]                          # (K,)
    rep, group = _alias_groups(phi)
    indicator = np.zeros((len(group), rep.shape[1]))                    # mode -> its group
    indicator[np.flatnonzero(group >= 0), group[group >= 0]] = 1.0
    eye = np.eye(phi.shape[0])
    out = np.empty((len(omega), modes.n_modes), dtype=complex)
    chunk = max(1, min(_CHUNK, _BATCH_ENTRIES // max(phi.shape[0] * max(phi.shape), 1)))
    for start in range(0, len(omega), chunk):
        om = omega[start:start + chunk]
        gap = _modal_gap(modes, om)                                      # (F, K)
        near = np.abs(gap) < _NEAR_MODE * modes.angular_frequency[None, :] ** 2
        dinv = 1.0 / np.where(near, 1.0, gap)
        stiff = _support_stiffness(track, om, lam)                       # (F, N)
        # Free rail's receptance between the supports, H = Phi diag(dinv) Phi^T (real), and the
        # rail-seat displacements w of (I + H S) w = g; the support forces are S w.
        summed = dinv @ indicator                                        # (F, G)
        h = np.matmul(rep[None, :, :] * summed[:, None, :], rep.T)       # (F, N, N)
        g = (dinv * y_force) @ phi.T                                     # (F, N)
        w = _solve_batch(eye + h * stiff[:, None, :], g)
        out[start:start + chunk] = dinv * (y_force - (stiff * w) @ phi)
        for i in np.flatnonzero(near.any(axis=1)):
            out[start + i] = _near_mode_solve(phi, y_force, gap[i], near[i], stiff[i])
    return out


def _solve_batch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``a[f] x[f] = b[f]`` for every frequency; a frequency where the track is exactly
    resonant (only possible without damping) gets an infinite response."""
    try:
        return np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.empty(b.shape, dtype=complex)
        for i in range(len(a)):
            try:
                out[i] = np.linalg.solve(a[i], b[i])
            except np.linalg.LinAlgError:
                out[i] = complex(np.inf, 0.0)
        return out


def _near_mode_solve(phi, y_force, gap, near, stiff) -> np.ndarray:
    """One frequency within ``_NEAR_MODE`` of free-rail frequencies: those modes ``s`` stay
    unknowns beside ``w`` (no division by their vanishing gap):
    ``(I + H_r S) w - Phi_s q_s = g_r`` and ``Phi_s^T S w + gap_s q_s = Y_s``."""
    r = ~near
    dinv = 1.0 / gap[r]
    phi_r, phi_s = phi[:, r], phi[:, near]
    n, ns = phi.shape[0], int(near.sum())
    h = (phi_r * dinv) @ phi_r.T
    a = np.zeros((n + ns, n + ns), dtype=complex)
    a[:n, :n] = np.eye(n) + h * stiff[None, :]
    a[:n, n:] = -phi_s
    a[n:, :n] = phi_s.T * stiff[None, :]
    # A mode with a node at every support is truly resonant at its frequency: its gap is
    # replaced by a round-off-sized one, giving a huge but finite response (the pole).
    gs = gap[near]
    tiny = 1e-15 * np.max(np.abs(phi_s) ** 2 * np.abs(stiff).max(), initial=1.0)
    a[n:, n:] = np.diag(np.where(gs == 0.0, tiny, gs))
    rhs = np.concatenate([(dinv * y_force[r]) @ phi_r.T, y_force[near]])
    try:
        sol = np.linalg.solve(a, rhs)
    except np.linalg.LinAlgError:  # exactly resonant without damping
        sol = np.full(n + ns, complex(np.inf, 0.0))
    w, q_s = sol[:n], sol[n:]
    out = np.empty(phi.shape[1], dtype=complex)
    out[r] = dinv * (y_force[r] - (stiff * w) @ phi_r)
    out[near] = q_s
    return out


def receptance(track: Track, frequency, position="midspan", response_position=None, *,
               rail_model: str | None = None, n_modes: int | None = None) -> Receptance:
    """Point or transfer receptance of the track [m/N] over frequency.

    The rail displacement at ``response_position`` per unit vertical harmonic force at
    ``position``, from the same model as the time domain (the track's rail modes, pads,
    sleepers, ballast with shear, subgrade), solved directly at each frequency.

    Parameters
    ----------
    track : Track
        The track (its ``rail_model`` and ``n_modes`` unless overridden).
    frequency : array_like
        Frequencies ``f`` [Hz], >= 0 (0 gives the static flexibility).
    position : {"midspan", "sleeper"} or float, optional
        Where the force acts (see :func:`track_position`) [m].
    response_position : {"midspan", "sleeper"} or float, optional
        Where the displacement is read [m]; default ``position`` (point receptance).
    rail_model : {"euler", "timoshenko"}, optional
        Override the track's rail model.
    n_modes : int, optional
        Override the track's mode count ``K``.

    Returns
    -------
    Receptance

    Examples
    --------
    >>> import numpy as np, railviz
    >>> track = railviz.presets.track("uic60-elastic-sand")
    >>> r = railviz.receptance(track, np.geomspace(50, 3000, 500), "sleeper",
    ...                        rail_model="timoshenko")
    >>> r.to_dataframe().columns[:3].tolist()
    ['frequency_Hz', 'receptance_real_m_N', 'receptance_imag_m_N']
    """
    f = _check_frequency(frequency)
    track, modes = _resolve(track, rail_model, n_modes)
    x_force = track_position(track, position)
    x_resp = x_force if response_position is None else track_position(track, response_position)
    q = modal_response(track, modes, f, x_force)
    value = q @ modes.shapes([x_resp])[0]
    return Receptance(f, value, x_force, x_resp, track.rail_model, modes.n_modes, track.name)


def _decay_positions(track: Track, x0: float, distances) -> np.ndarray:
    """Response positions for the decay rate, towards the longer side of ``x0``."""
    if distances is None:
        d = np.asarray(DECAY_DISTANCES) * track.sleeper_spacing
        room = max(x0, track.length - x0) - track.sleeper_spacing
        d = d[d <= room + 1e-9]
    else:
        d = check_array_finite("distances", np.atleast_1d(np.asarray(distances, dtype=float)), "m")
        if d.ndim != 1 or len(d) < 2 or d[0] != 0.0 or np.any(np.diff(d) <= 0):
            raise ValueError(f"distances must start at 0 and increase [m], got {d.tolist()!r}")
    sign = 1.0 if track.length - x0 >= x0 else -1.0
    x = x0 + sign * d
    if np.any((x <= 0.0) | (x >= track.length)):
        raise ValueError(
            f"distances must stay on the rail (0, {track.length:g}) from x0 = {x0:g} m [m], "
            f"got up to {d[-1]:g}")
    if len(x) < 3:
        raise ValueError(f"the track is too short for a decay rate: {len(x)} positions fit")
    return x


def decay_rate(track: Track, *, fmin: float = 100.0, fmax: float = 5000.0,
               position="midspan", distances=None, points_per_band: int = 12,
               rail_model: str | None = None, n_modes: int | None = None) -> DecayRate:
    """Track decay rate [dB/m] by one-third-octave band, as the field measurement computes it.

    The transfer receptances ``A(x_n)`` from the excitation point ``x_0`` to positions ``x_n``
    along the rail are averaged in energy over each band and summed as in EN 15461:
    ``DR = 10 log10(e) / sum_n (|A(x_n)|^2 / |A(x_0)|^2) dx_n`` with
    ``dx_n = (x_{n+1} - x_{n-1}) / 2`` (half intervals at the ends). For a single wave
    ``|A|^2 ~ e^{-2 beta x}`` this is ``20 log10(e) beta = 8.686 beta`` dB/m.

    Parameters
    ----------
    track : Track
    fmin, fmax : float, optional
        Range of band centres [Hz] (the standard's 100–5000 Hz by default).
    position : {"midspan", "sleeper"} or float, optional
        Excitation point ``x_0`` [m].
    distances : array_like, optional
        Distances of the response positions from ``x_0`` [m], starting with 0; default
        :data:`DECAY_DISTANCES` sleeper spacings, those that fit one sleeper spacing short of
        the rail's end, towards the longer side.
    points_per_band : int, optional
        Frequencies per band, evenly spaced on a log scale [-].
    rail_model : {"euler", "timoshenko"}, optional
        Override the track's rail model.
    n_modes : int, optional
        Override the track's mode count.

    Returns
    -------
    DecayRate
    """
    points = check_integer("points_per_band", points_per_band, 2, 200)
    track, modes = _resolve(track, rail_model, n_modes)
    x0 = track_position(track, position)
    x = _decay_positions(track, x0, distances)
    nominal, exact = third_octave_bands(fmin, fmax)
    freq = band_frequencies(exact, points)
    q = modal_response(track, modes, freq.ravel(), x0)
    a2 = np.abs(q @ modes.shapes(x).T) ** 2                              # (F, n_positions)
    band = a2.reshape(len(exact), points, len(x)).mean(axis=1)          # (bands, positions)
    d = np.abs(x - x0)
    lower = float(decay_rate_summation(d, np.ones(len(d))))
    return DecayRate(nominal, decay_rate_summation(d, band), lower, x, freq,
                     track.rail_model, track.name)


# --------------------------------------------------------------------------------------------
# named resonances
# --------------------------------------------------------------------------------------------
def _bay_chain(track: Track):
    """Masses and springs of one sleeper bay moving in phase with all others."""
    masses = [track.rail_mass * track.sleeper_spacing, track.sleeper_mass]
    springs = [("rail_on_pads", 0, 1, track.rail_pad_stiffness)]
    if track.two_layer:
        springs.append(("track_on_ballast", 1, None, track.ballast_stiffness))
    else:
        masses.append(track.ballast_mass)
        springs.append(("track_on_ballast", 1, 2, track.ballast_stiffness))
        springs.append(("track_on_subgrade", 2, None, track.subgrade_stiffness))
    return np.array(masses), springs


def resonances(track: Track, rail_model: str | None = None) -> dict:
    """The track's named resonance frequencies [Hz].

    - ``track_on_ballast``, ``rail_on_pads`` (and ``track_on_subgrade`` for a track with
      ballast masses): the undamped natural frequencies of one sleeper bay (rail mass
      ``m_r l_s``, sleeper ``M_s``, ballast mass ``M_b`` on pad, ballast and subgrade springs)
      with every bay in phase, i.e. the cut-on frequencies of the infinitely long track at zero
      wavenumber (ballast shear does not act). Each is named after the spring that stores most
      of the mode's strain energy. The point receptance peaks within a few per cent of the
      lower ones.
    - ``pinned_pinned``: the rail bending between sleepers with a node at every sleeper, a
      half wavelength of ``l_s``: ``(pi / l_s)^2 sqrt(EI / m_r) / (2 pi)`` for the Euler rail,
      the bending branch of the Timoshenko frequency equation at wavenumber ``pi / l_s`` for the
      Timoshenko rail.

    Parameters
    ----------
    track : Track
    rail_model : {"euler", "timoshenko"}, optional
        Override the track's rail model (changes only ``pinned_pinned``).

    Returns
    -------
    dict
        ``{name: frequency [Hz]}`` in increasing frequency; :data:`RESONANCE_LABELS` names them
        in words.
    """
    if not isinstance(track, Track):
        raise ValueError(f"track must be a Track, got {type(track).__name__}")
    if rail_model is not None:
        track = track.replace(rail_model=rail_model)
    masses, springs = _bay_chain(track)
    n = len(masses)
    k = np.zeros((n, n))
    for _, i, j, rate in springs:
        c = np.zeros(n)
        c[i] = 1.0
        if j is not None:
            c[j] = -1.0
        k += rate * np.outer(c, c)
    # Symmetric form M^-1/2 K M^-1/2.
    s = 1.0 / np.sqrt(masses)
    lam, vec = np.linalg.eigh(s[:, None] * k * s[None, :])
    shapes = s[:, None] * vec                                              # displacements
    energy = np.empty((len(springs), n))
    for r, (_, i, j, rate) in enumerate(springs):
        stretch = shapes[i] - (shapes[j] if j is not None else 0.0)
        energy[r] = rate * stretch**2
    energy /= energy.sum(axis=0, keepdims=True)
    out = {}
    free = list(range(n))
    # Give each spring the mode that strains it most, strongest claims first.
    for r in np.argsort(-energy.max(axis=1)):
        m = max(free, key=lambda col: energy[r, col])
        free.remove(m)
        out[springs[r][0]] = math.sqrt(max(lam[m], 0.0)) / (2.0 * math.pi)
    kap = math.pi / track.sleeper_spacing
    if track.rail_model == "timoshenko":
        omega_pp = float(timoshenko_frequencies(
            track.rail_bending_stiffness, track.rail_mass, kap,
            shear_stiffness=track.rail_shear_stiffness,
            rotary_inertia=track.rail_rotary_inertia)[0])
    else:
        omega_pp = kap**2 * math.sqrt(track.rail_bending_stiffness / track.rail_mass)
    out["pinned_pinned"] = omega_pp / (2.0 * math.pi)
    return dict(sorted(out.items(), key=lambda item: item[1]))
