"""The built-in controllers and estimators by name, and the loading of a user's controller.

A controller ``kind`` is a built-in's name (:data:`CONTROLLERS`),
``"package.module:factory"`` (an importable module) or ``"file.py:factory"``
(a Python file, relative to the scenario file's folder);
:func:`resolve_controller` turns it into the factory, and raises
:class:`ControllerImportError` (bad input) when it cannot.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from trailersim.control.protocol import Context, Controller


@dataclass(frozen=True)
class Builtin:
    """A built-in controller: its factory (``"module:attribute"``, imported when used) and a description."""

    factory: str
    description: str


CONTROLLERS: dict[str, Builtin] = {
    "vltm": Builtin(
        "trailersim.control.vltm:make",
        "Virtual Link Tracking Method + recursive input map (the paper's), the reference slowed online",
    ),
    "lq_path": Builtin(
        "trailersim.control.lq_path:make",
        "LQ path following with steady-state feedforward, gains per curvature (Ljungqvist et al., JFR 2019)",
    ),
    "pursuit_lq": Builtin(
        "trailersim.control.pursuit_lq:make",
        "pure pursuit by the last trailer + LQ on the hitch angles (Evestedt, Ljungqvist, Axehill, IV 2016)",
    ),
}
HITCH_ESTIMATORS: dict[str, str] = {
    "raw": "the potentiometer readings as they are",
    "observer": "chain-model prediction pulled towards the readings (time constant hitch_filter_s)",
    "kalman": "EKF on the chain model driven by the applied commands, potentiometer biases as states",
}
POSE_ESTIMATORS: dict[str, str] = {
    "raw": "the last localisation fix, held",
    "dead_reckoning": "each fix resets, wheel odometry carries the pose in between",
    "ekf": "EKF fusing the fixes with wheel odometry",
}


class ControllerImportError(ValueError):
    """A controller ``kind`` that names no built-in and cannot be imported."""


def _load_file(path: Path):
    """The module of a Python file, loaded once per process and content (an edited file loads anew)."""
    name = f"trailersim_user_{hashlib.sha1(str(path).encode() + path.read_bytes()).hexdigest()[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _import(spec: str, base: Path) -> Callable[[Context], Controller]:
    module_name, sep, attribute = spec.rpartition(":")
    if not sep or not module_name or not attribute:
        raise ControllerImportError(
            f"a built-in controller ({', '.join(CONTROLLERS)}), package.module:factory or file.py:factory, "
            f"got {spec!r}"
        )
    try:
        if module_name.endswith(".py"):
            path = (base / module_name).resolve()
            if not path.is_file():
                raise FileNotFoundError(f"no such file {path}")
            module = _load_file(path)
        else:
            module = importlib.import_module(module_name)
    except Exception as err:  # any failure to import is the user's to see
        raise ControllerImportError(
            f"an importable module for {spec!r} ({type(err).__name__}: {err})"
        ) from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise ControllerImportError(f"a callable {attribute!r} in module {module_name!r} for {spec!r}")
    return factory


def is_builtin(kind: str) -> bool:
    return kind in CONTROLLERS


def resolve_controller(kind: str, base: str | Path = ".") -> Callable[[Context], Controller]:
    """The factory of a controller ``kind``.

    Args:
        kind: a built-in's name, ``package.module:factory`` or ``file.py:factory``.
        base: the folder a ``file.py`` is relative to (the scenario file's).

    Raises:
        ControllerImportError: the message says what was expected.
    """
    return _import(CONTROLLERS[kind].factory if kind in CONTROLLERS else kind, Path(base))


def source_digest(kind: str, base: str | Path = ".") -> str:
    """SHA-256 of a user controller's source file ("" for a built-in): an edited controller is a new run."""
    if kind in CONTROLLERS:
        return ""
    module_name = kind.rpartition(":")[0]
    if module_name.endswith(".py"):
        path = (Path(base) / module_name).resolve()
    else:
        spec = importlib.util.find_spec(module_name)
        path = Path(spec.origin) if spec and spec.origin else None
    return hashlib.sha256(path.read_bytes()).hexdigest() if path and path.is_file() else ""
