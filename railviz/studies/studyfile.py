"""Study files: read a :class:`~railviz.studies.Study` from TOML (format in ``docs/studies.md``).

Errors name the file, the case or table, the key and the problem, and are raised before
anything runs: every case is checked as :func:`railviz.simulate` would check it
(:func:`railviz.studies.validate.check_case`). Writing is :meth:`Study.to_toml`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import tomllib
from pathlib import Path

from railviz import presets
from railviz._validation import MAX_TASKS, without_file_content
from railviz.studies.case import Case, irregularity_from_dict
from railviz.studies.design import Study, StudyDefinitionError, design
from railviz.studies.validate import check_case
from railviz.track import Track
from railviz.vehicle import Vehicle

__all__ = ["load_study", "study_from_toml", "StudyDefinitionError", "MAX_STUDY_FILE"]

#: Largest study file read [bytes]: the written-out paper study (64 cases) takes 60 kB.
MAX_STUDY_FILE = 64 * 2**20

_CASE_KEYS = ("vehicle", "track", "speed", "speed_kmh", "irregularity", "n_vehicles", "spacing",
              "dt", "n_modes", "initial", "filter_cutoff", "observe", "labels")
_STUDY_KEYS = ("name", "samples", "seed", "percentiles")
_TOP_KEYS = ("study", "design", "defaults", "grid", "case")


def load_study(path: str | os.PathLike) -> Study:
    """Read a study from a TOML file (see ``docs/studies.md``).

    Raises
    ------
    StudyDefinitionError
        Naming the file, where in it, the key and the problem.
    FileNotFoundError
        When the file does not exist.
    """
    path = Path(path)
    if path.is_dir():
        raise StudyDefinitionError(f"{path}: is a folder, not a study file")
    size = path.stat().st_size
    if size > MAX_STUDY_FILE:
        raise StudyDefinitionError(
            f"{path}: {size / 2**20:.0f} MiB, more than the {MAX_STUDY_FILE // 2**20} MiB a study "
            "file may have (use [grid] or [design] tables instead of listing cases)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise StudyDefinitionError(f"{path}: not a UTF-8 text (TOML) file") from None
    return study_from_toml(text, source=str(path), base_dir=path.parent)


def study_from_toml(text: str, *, source: str = "<string>", base_dir=".") -> Study:
    """Build a :class:`Study` from TOML text (see :func:`load_study`)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyDefinitionError(f"{source}: not valid TOML: {exc}") from None
    return _study_from_dict(doc, source, Path(base_dir))


def _fail(source, where, msg):
    raise StudyDefinitionError(f"{source}: {where}: {without_file_content(msg)}") from None


def _check_keys(source, where, table, valid):
    for key in table:
        if key not in valid:
            _fail(source, where, f"unknown key {key!r} (valid keys: {', '.join(valid)})")


def _study_from_dict(doc: dict, source: str, base_dir: Path) -> Study:
    _check_keys(source, "top level", doc, _TOP_KEYS)
    head = doc.get("study", {})
    if not isinstance(head, dict):
        _fail(source, "study", "must be a table [study]")
    _check_keys(source, "[study]", head, _STUDY_KEYS)
    cases: list[Case] = []

    if "design" in doc:
        spec = doc["design"]
        if isinstance(spec, str):
            spec = {"name": spec}
        if not isinstance(spec, dict) or "name" not in spec:
            _fail(source, "[design]", "must be a table with a 'name' key (e.g. name = \"paper\")")
        options = dict(spec)
        name = options.pop("name")
        try:
            cases.extend(design(name, **options))
        except (ValueError, TypeError) as exc:
            _fail(source, "[design]", str(exc))

    defaults = doc.get("defaults", {})
    if not isinstance(defaults, dict):
        _fail(source, "defaults", "must be a table [defaults]")
    _check_keys(source, "[defaults]", defaults, _CASE_KEYS)

    grid = doc.get("grid")
    if grid is not None:
        if not isinstance(grid, dict) or not grid:
            _fail(source, "[grid]", "must be a table of key = [values]")
        cases.extend(_grid_cases(grid, defaults, source, base_dir))

    entries = doc.get("case", [])
    if not isinstance(entries, list):
        _fail(source, "case", "must be an array of tables [[case]]")
    for i, entry in enumerate(entries, start=1):
        where = f"[[case]] {i}"
        if not isinstance(entry, dict):
            _fail(source, where, "must be a table")
        _check_keys(source, where, entry, _CASE_KEYS)
        cases.append(_case_from_table({**defaults, **entry}, {}, source, where, base_dir))

    if not cases:
        if defaults:
            cases.append(_case_from_table(defaults, {}, source, "[defaults]", base_dir))
        else:
            _fail(source, "top level", "no cases: give [design], [grid] or [[case]] tables")

    kwargs = {}
    if "name" in head:
        kwargs["name"] = head["name"]
    if "samples" in head:
        kwargs["n_samples"] = head["samples"]
    if "seed" in head:
        kwargs["seed"] = head["seed"]
    if "percentiles" in head:
        if not isinstance(head["percentiles"], list):
            _fail(source, "[study] percentiles", "must be a list of numbers in [0, 100]")
        kwargs["percentiles"] = tuple(head["percentiles"])
    try:
        return Study(tuple(cases), **kwargs)
    except ValueError as exc:
        _fail(source, "[study]", str(exc))


def _grid_cases(grid, defaults, source, base_dir) -> list[Case]:
    axes = []  # (key, [(value, overrides-or-None), ...])
    for key, values in grid.items():
        where = f"[grid] {key}"
        if key not in _CASE_KEYS or key == "labels":
            _fail(source, where, "unknown key (valid keys: "
                  + ", ".join(k for k in _CASE_KEYS if k != "labels") + ")")
        if key in ("vehicle", "track") and isinstance(values, dict):
            # parameter sweeps: track.rail_pad_stiffness = [...]
            for field, vals in values.items():
                if not isinstance(vals, list) or not vals:
                    _fail(source, f"[grid] {key}.{field}", "must be a non-empty list of values")
                axes.append((f"{key}.{field}", vals))
            continue
        if not isinstance(values, list) or not values:
            _fail(source, where, "must be a non-empty list of values")
        axes.append((key, values))
    n_points = math.prod(len(vals) for _, vals in axes)
    if n_points > MAX_TASKS:
        sizes = " x ".join(str(len(vals)) for _, vals in axes)
        _fail(source, "[grid]", f"{sizes} = {n_points} points, more than the {MAX_TASKS} tasks "
              "a study may have")
    out = []
    for combo in itertools.product(*(vals for _, vals in axes)):
        point, overrides, labels, parts = {}, {"vehicle": {}, "track": {}}, {}, []
        for (key, _), value in zip(axes, combo):
            if "." in key:
                obj, field = key.split(".", 1)
                overrides[obj][field] = value
                labels[f"{obj}_{field}"] = value
                parts.append(f"{key}={value!r}")
            else:
                point[key] = value
                parts.append(f"{key}={value!r}" if not isinstance(value, dict) else key)
        where = "[grid] point (" + ", ".join(parts) + ")"
        table = {**defaults, **point}
        if labels:
            table["labels"] = {**labels, **dict(table.get("labels", {}))}
        out.append(_case_from_table(table, overrides, source, where, base_dir))
    return out


def _model(kind, value, changes, source, where):
    """Vehicle/Track from a preset name, a {preset=..., field=...} table or a full table."""
    cls = Vehicle if kind == "vehicle" else Track
    lookup = presets.vehicle if kind == "vehicle" else presets.track
    names = presets.vehicle_names() if kind == "vehicle" else presets.track_names()
    fields = [f.name for f in dataclasses.fields(cls)]
    if isinstance(value, str):
        table = {"preset": value}
    elif isinstance(value, dict):
        table = dict(value)
    else:
        _fail(source, f"{where} {kind}",
              f"must be a preset name ({', '.join(names)}) or a table of parameters, got {value!r}")
    table.update(changes)
    for key in table:
        if key != "preset" and key not in fields:
            _fail(source, f"{where} {kind}",
                  f"unknown parameter {key!r} (valid: preset, {', '.join(fields)})")
    preset = table.pop("preset", None)
    try:
        if preset is not None:
            if not isinstance(preset, str):
                raise ValueError(f"preset must be a name ({', '.join(names)}), got {preset!r}")
            model = lookup(preset)
            if not table:
                return model.name if model.name in names else preset
            return dataclasses.replace(model, **table)
        missing = [f.name for f in dataclasses.fields(cls)
                   if f.default is dataclasses.MISSING and f.name not in table]
        if missing:
            raise ValueError(f"missing parameter {missing[0]!r} (or give preset = NAME)")
        return cls(**table)
    except (ValueError, TypeError) as exc:
        _fail(source, f"{where} {kind}", str(exc))


def _case_from_table(table, overrides, source, where, base_dir) -> Case:
    table = dict(table)
    for key in ("vehicle", "track"):
        if key not in table:
            _fail(source, where, f"missing key {key!r}")
    if "speed" in table and "speed_kmh" in table:
        _fail(source, where, "give either 'speed' [m/s] or 'speed_kmh' [km/h], not both")
    if "speed" not in table and "speed_kmh" not in table:
        _fail(source, where, "missing key 'speed' [m/s] (or 'speed_kmh' [km/h])")
    vehicle = _model("vehicle", table.pop("vehicle"), overrides.get("vehicle", {}), source, where)
    track = _model("track", table.pop("track"), overrides.get("track", {}), source, where)
    labels = table.pop("labels", {})
    if not isinstance(labels, dict):
        _fail(source, f"{where} labels", "must be a table of name = value")
    irr = table.pop("irregularity", None)
    try:
        specs = _irregularity(irr, base_dir)
    except (ValueError, TypeError) as exc:
        _fail(source, f"{where} irregularity", str(exc))
    kwargs = {}
    for key in ("n_vehicles", "spacing", "dt", "n_modes", "initial", "filter_cutoff", "observe"):
        if key in table:
            kwargs[key] = table.pop(key)
    if kwargs.get("filter_cutoff") == "none":  # TOML has no null: unfiltered accelerations
        kwargs["filter_cutoff"] = None
    for key, value in kwargs.items():
        if value is not None:
            _check_type(source, where, key, value)
    try:
        if "speed_kmh" in table:
            value = table.pop("speed_kmh")
            _check_type(source, where, "speed_kmh", value)
            case = Case.from_kmh(vehicle, track, value, specs, labels=labels, **kwargs)
        else:
            value = table.pop("speed")
            _check_type(source, where, "speed", value)
            case = Case(vehicle, track, value, specs, labels=labels, **kwargs)
        check_case(case)
        return case
    except (ValueError, TypeError) as exc:
        _fail(source, where, str(exc))


_TYPES = {
    "speed": (float, "a number [m/s]"),
    "speed_kmh": (float, "a number [km/h]"),
    "spacing": (float, "a number [m]"),
    "dt": (float, "a number [s]"),
    "filter_cutoff": (float, 'a number [Hz] or "none"'),
    "n_vehicles": (int, "an integer"),
    "n_modes": (int, "an integer"),
    "initial": (str, "a string"),
    "observe": (list, "a position [m] or a list of positions [m]"),
}


def _check_type(source, where, key, value):
    kind, text = _TYPES[key]
    if kind is list:  # observation points: one number or a list of numbers
        items = value if isinstance(value, list) else [value]
        ok = bool(items) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                 for v in items)
        if not ok:
            _fail(source, f"{where} {key}", f"must be {text}, got {value!r}")
        return
    ok = (isinstance(value, str) if kind is str
          else isinstance(value, int) and not isinstance(value, bool) if kind is int
          else isinstance(value, (int, float)) and not isinstance(value, bool))
    if not ok:
        _fail(source, f"{where} {key}", f"must be {text}, got {value!r}")


def _irregularity(value, base_dir: Path):
    if value is None:
        return None
    if isinstance(value, str):
        return value
    items = value if isinstance(value, list) else [value]
    specs = []
    for item in items:
        if isinstance(item, str):
            specs.append(item)
            continue
        if not isinstance(item, dict):
            raise ValueError(f"must be a spectrum name or a table, got {item!r}")
        item = dict(item)
        if item.get("kind") == "profile" and "path" in item:
            item["path"] = str((base_dir / item["path"]).resolve())
        specs.append(irregularity_from_dict(item))
    return tuple(specs) if isinstance(value, list) else specs[0]


