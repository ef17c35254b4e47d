"""Public functions and classes document every parameter in a numpydoc section.

The check walks the modules of the package (every one has a layer in
:data:`test_layers.LAYERS`) and, in each, the functions and classes that are public (no leading
underscore) and defined there (not imported), and the public methods those classes define. A
function or method that takes parameters needs a ``Parameters`` section naming each of them,
and names no parameter it does not take; a class is read the same way from the arguments of
its constructor, in a ``Parameters`` or (for a dataclass of results) an ``Attributes``
section, and a ``param.Parameterized`` class gives each of its parameters a ``doc`` instead.
Exceptions are left out (their arguments are the message). ``self``, ``cls`` and names with a
leading underscore need no entry.

Only the modules in :data:`CHECKED` are held to this yet; the others are listed by
``python tests/test_docstrings.py --all``.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import warnings

import param
import pytest
from numpydoc.docscrape import NumpyDocString
from test_layers import layer_of, module_files

#: Modules (and packages, by prefix) whose public functions and classes are checked.
CHECKED = ("railviz.app", "railviz.solver", "railviz.simulation", "railviz.studies.store")


def _documented(doc: str, sections) -> tuple[set[str] | None, str]:
    """Names documented in the docstring's ``sections`` (None: no such section) and a parse error."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            parsed = NumpyDocString(inspect.cleandoc(doc or ""))
    except Exception as exc:  # noqa: BLE001 - any failure to read the docstring is a finding
        return None, f"{type(exc).__name__}: {exc}"
    entries = [entry for section in sections for entry in parsed[section]]
    if not entries:
        return None, ""
    return {n.strip().lstrip("*") for entry in entries for n in entry.name.split(",")}, ""


def _signature(obj) -> list[str] | None:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # a builtin or compiled object without one
        return None
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")
            and not p.name.startswith("_")]


def _function_findings(where: str, fn) -> list[str]:
    params = _signature(fn)
    if not params:
        return []
    documented, error = _documented(inspect.getdoc(fn), ["Parameters"])
    if error:
        return [f"{where}: numpydoc cannot read its docstring ({error})"]
    if documented is None:
        return [f"{where}: no Parameters section ({', '.join(params)})"]
    out = [f"{where}: parameter {name!r} is not documented" for name in params if name not in documented]
    out += [f"{where}: documents {name!r}, which it does not take" for name in sorted(documented - set(params))]
    return out


def _constructor_parameters(cls) -> list[str]:
    """The arguments a class's constructor takes; of a Parameterized class, those its own
    ``__init__`` names (its param parameters carry a ``doc`` each)."""
    if not issubclass(cls, param.Parameterized):
        return _signature(cls) or []
    init = next((c.__dict__["__init__"] for c in cls.__mro__ if "__init__" in c.__dict__), None)
    if init is None or not init.__module__.startswith("railviz"):
        return []
    return [p.name for p in inspect.signature(init).parameters.values()
            if p.name != "self" and p.kind is not p.VAR_KEYWORD and not p.name.startswith("_")]


def _class_findings(where: str, cls) -> list[str]:
    if issubclass(cls, BaseException):
        return []
    out = []
    if issubclass(cls, param.Parameterized):
        for name, p in cls.param.objects("existing").items():
            if name != "name" and not name.startswith("_") and not (p.doc or "").strip():
                out.append(f"{where}: parameter {name!r} has no doc")
    params = _constructor_parameters(cls)
    if not params:
        return out
    doc = cls.__dict__.get("__doc__")
    doc = doc if isinstance(doc, str) else cls.__doc__  # param's classes make __doc__ a property
    documented, error = _documented(doc, ["Parameters", "Attributes"])
    if error:
        return out + [f"{where}: numpydoc cannot read its docstring ({error})"]
    if documented is None:
        return out + [f"{where}: no Parameters or Attributes section ({', '.join(params)})"]
    return out + [f"{where}: parameter {name!r} is not documented" for name in params
                  if name not in documented]


def findings(module_name: str) -> list[str]:
    """What the public functions and classes of one module leave undocumented, one line each."""
    module = importlib.import_module(module_name)
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        where = f"{module_name}.{name}"
        if inspect.isfunction(obj):
            out += _function_findings(where, obj)
        elif inspect.isclass(obj):
            out += _class_findings(where, obj)
            for method_name, attr in vars(obj).items():
                method = attr.__func__ if isinstance(attr, (staticmethod, classmethod)) else attr
                if not method_name.startswith("_") and inspect.isfunction(method):
                    out += _function_findings(f"{where}.{method_name}", method)
    return out


def checked_modules(prefixes=CHECKED) -> list[str]:
    """The package's modules under ``prefixes`` (each one with its layer)."""
    names = [m for m in module_files() if any(m == p or m.startswith(p + ".") for p in prefixes)]
    for m in names:
        layer_of(m)  # raises for a module the layer test does not know
    return names


@pytest.mark.parametrize("module_name", checked_modules())
def test_public_functions_and_classes_document_their_parameters(module_name):
    found = findings(module_name)
    assert not found, "\n".join(found)


def test_the_check_sees_the_checked_modules():
    names = checked_modules()
    assert {"railviz.app.state", "railviz.app.plots", "railviz.solver.problem",
            "railviz.studies.store"} <= set(names)
    assert all(m.startswith(CHECKED) for m in names)


def test_the_check_finds_what_is_undocumented(tmp_path, monkeypatch):
    (tmp_path / "planted_docs.py").write_text('''
import dataclasses
import param


def good(speed, *rest, **options):
    """Fine.

    Parameters
    ----------
    speed : float
        Running speed [m/s].
    *rest, **options
        Passed on.
    """


def bare(speed):
    """No sections."""


def short(speed, dt):
    """One missing, one stale.

    Parameters
    ----------
    speed, length : float
        [m/s], [m].
    """


def _private(x):
    pass


@dataclasses.dataclass
class Pair:
    """A result.

    Attributes
    ----------
    first : float
        [m].
    """

    first: float
    second: float


class Controls(param.Parameterized):
    """Parameters carry their doc."""

    speed = param.Number(1.0, doc="Running speed [km/h].")
    seed = param.Integer(1)

    def set_speed(self, value):
        """A method: its parameters too."""

    @staticmethod
    def convert(value):
        """Convert.

        Parameters
        ----------
        value : float
            [km/h].
        """


class Refused(ValueError):
    """An exception: left out."""
''')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert findings("planted_docs") == [
        "planted_docs.bare: no Parameters section (speed)",
        "planted_docs.short: parameter 'dt' is not documented",
        "planted_docs.short: documents 'length', which it does not take",
        "planted_docs.Pair: parameter 'second' is not documented",
        "planted_docs.Controls: parameter 'seed' has no doc",
        "planted_docs.Controls.set_speed: no Parameters section (value)",
    ]


if __name__ == "__main__":  # list what the whole package leaves undocumented
    every = [m for m in module_files()] if "--all" in sys.argv else checked_modules()
    lines = [line for m in every for line in findings(m)]
    print("\n".join(lines) or "nothing undocumented")
    print(f"{len(lines)} findings in {len(every)} modules", file=sys.stderr)
