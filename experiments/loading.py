"""The code an experiment names: its robots' controller class and its own measurement function.

A name is written ``package.module:Name`` (imported as Python imports it) or ``path/to/file.py:Name`` (a
file, relative to the experiment file that names it); the project's own controllers also go by a short
name (``BUILT_IN``). ``canonical`` turns a name into the form a run records: short names expanded, file
paths made absolute. A file's text travels with the tasks that run it (``load``'s ``texts``), so that a
worker on another machine builds the very same code, and its SHA-256 is part of the experiment, so that
a run folder made with another version of the file is told apart.

Everything a user can get wrong here raises ``LoadError`` with one sentence.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import sys
import types
from pathlib import Path
from typing import Mapping

from experiments.errors import UserError

#: The project's controllers, by short name.
BUILT_IN = {
    "clustering": "controllers.clustering:ClusteringController",
    "braitenberg": "controllers.braitenberg:BraitenbergAvoider",
    "random-walk": "controllers.random_walk:RandomWalker",
}
DEFAULT_CONTROLLER = BUILT_IN["clustering"]


class LoadError(UserError, ValueError):
    """Code an experiment names that cannot be found or used; the message is one sentence."""


def canonical(spec: str, base: Path | None = None) -> str:
    """``spec`` as a run records it: a short name expanded, a file's path made absolute (from ``base``,
    default the current folder).

    Raises:
      LoadError: for a name that is neither ``module:Name`` nor ``file.py:Name`` nor a short name.
    """
    if not isinstance(spec, str):
        raise LoadError(f"A code name must be text like 'package.module:Name' or 'file.py:Name', not {spec!r}")
    spec = BUILT_IN.get(spec, spec)
    where, _, name = spec.rpartition(":")
    if not where or not name.isidentifier():
        known = ", ".join(BUILT_IN)
        raise LoadError(f"'{spec}' names no code: write 'package.module:Name' or 'path/to/file.py:Name' "
                        f"(or one of {known})")
    if where.endswith(".py"):
        path = Path(where).expanduser()
        if not path.is_absolute():
            path = (base or Path.cwd()) / path
        return f"{path.resolve()}:{name}"
    if not all(part.isidentifier() for part in where.split(".")):
        raise LoadError(f"'{where}' in '{spec}' is not a module name (a file's name ends with .py)")
    return spec


def source_file(spec: str) -> Path | None:
    """The file a canonical ``spec`` names, or None for a module."""
    where = spec.rpartition(":")[0]
    return Path(where) if where.endswith(".py") else None


def read_text(path: Path, what: str) -> str:
    """The text of a file an experiment names.

    Raises:
      LoadError: when it cannot be read as UTF-8 text.
    """
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise LoadError(f"There is no {what} file {path}")
    except IsADirectoryError:
        raise LoadError(f"The {what} file {path} is a folder")
    except UnicodeDecodeError:
        raise LoadError(f"The {what} file {path} is not UTF-8 text")
    except OSError as error:
        raise LoadError(f"The {what} file {path} cannot be read ({error.strerror or error})")


def digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def load(spec: str, texts: Mapping[str, str] | None = None, what: str = "code"):
    """The object a canonical ``spec`` names. A file is run from ``texts[path]`` where given, else read.

    Raises:
      LoadError: for a module that cannot be imported, a file that is missing or fails to run, or a name
        it does not define.
    """
    where, _, name = spec.rpartition(":")
    path = source_file(spec)
    if path is None:
        try:
            module = _import(where)
        except ModuleNotFoundError as error:
            raise LoadError(f"There is no module '{error.name}' for the {what} '{spec}'")
        except Exception as error:
            raise LoadError(f"The module '{where}' of the {what} '{spec}' fails on import "
                            f"({type(error).__name__}: {error})")
    else:
        text = (texts or {}).get(str(path))
        module = _run_file(path, read_text(path, what) if text is None else text, what)
    try:
        return getattr(module, name)
    except AttributeError:
        raise LoadError(f"{where} defines no '{name}' for the {what} '{spec}'")


def _import(name: str) -> types.ModuleType:
    """The module ``name`` as Python imports it or, failing that, from the current folder, as ``python -m``
    would find it there. The folder is on the module search path only while that import runs: left there,
    a folder of its own named like one of the project's packages (a reproduction's ``pfsm/``) would stand
    for it in every later import."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        here = str(Path.cwd())
        if error.name != name.partition(".")[0] or here in sys.path or "" in sys.path:
            raise
    sys.path.insert(0, here)
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(here)


def _run_file(path: Path, text: str, what: str) -> types.ModuleType:
    """The module of a file's text, run once per process and text: it is kept in ``sys.modules`` under a
    name made of the file's and its text's (dataclasses and pickling look classes up there)."""
    name = f"khepera_user_{_identifier(path.stem)}_{digest(text)[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    module = types.ModuleType(name)
    module.__file__ = str(path)
    sys.modules[name] = module
    try:
        exec(compile(text, str(path), "exec"), module.__dict__)
    except Exception as error:
        del sys.modules[name]
        line = getattr(error, "lineno", None) if isinstance(error, SyntaxError) else _line_in(error, path)
        at = f", line {line}" if line else ""
        raise LoadError(f"The {what} file {path} fails when run{at} ({type(error).__name__}: {error})")
    return module


def _identifier(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text)


def _line_in(error: BaseException, path: Path) -> int | None:
    frames = [f for f in inspect.getinnerframes(error.__traceback__, 0) if f.filename == str(path)]
    return frames[-1].lineno if frames else None


def controller_class(spec: str, texts: Mapping[str, str] | None = None) -> type:
    """The controller class ``spec`` names, checked to be a class with a ``step`` method.

    Raises:
      LoadError: as ``load``, and for an object that is no class or has no ``step``.
    """
    cls = load(spec, texts, "controller")
    if not inspect.isclass(cls):
        raise LoadError(f"The controller '{spec}' is a {type(cls).__name__}, not a class")
    if not callable(getattr(cls, "step", None)):
        raise LoadError(f"The controller class '{spec}' has no step(robot, time) method")
    return cls


def build_controller(cls: type, arguments: Mapping, rng, spec: str = ""):
    """One controller: ``cls(**arguments)``, with ``rng=rng`` too where ``cls`` takes an ``rng``.

    Raises:
      LoadError: for arguments the class does not take, or a constructor that fails.
    """
    try:
        signature = inspect.signature(cls)
    except (TypeError, ValueError):
        signature = None
    given = dict(arguments)
    if signature is not None:
        takes_rng = "rng" in signature.parameters
        if takes_rng:
            given["rng"] = rng
        try:
            signature.bind(**given)
        except TypeError as error:
            raise LoadError(f"The controller '{spec or cls.__name__}' cannot take these arguments ({error})")
    try:
        return cls(**given)
    except Exception as error:
        raise LoadError(f"The controller '{spec or cls.__name__}' cannot be built with these arguments "
                        f"({type(error).__name__}: {str(error).rstrip('.')})")


def measure_function(spec: str, texts: Mapping[str, str] | None = None):
    """The measurement function ``spec`` names.

    Raises:
      LoadError: as ``load``, and for an object that cannot be called.
    """
    function = load(spec, texts, "measure")
    if not callable(function):
        raise LoadError(f"The measure '{spec}' is a {type(function).__name__}, not a function")
    return function
