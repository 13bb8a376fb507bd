"""rdaa from Python: check and run units-checked rotorcraft studies, evaluate model modules.

Everything runs in the same compiled engine as the ``rdaa`` command line (the same loader,
checker, compiled plans and batched lanes), so results are bit-identical to ``rdaa run`` and
``rdaa eval --csv``.

Units: plain numbers given to a :class:`Model` are SI (newtons, metres, kg/m^3, m/s, W).
A ``(value, "unit")`` pair or a string ``"25.2 N"`` is converted to SI and its dimension
checked against the input's. Outputs are returned in SI; each model lists its units.
"""

from __future__ import annotations

import array as _array
import json as _json
import os as _os

from . import _native

__all__ = [
    "Diagnostic",
    "StudyError",
    "Result",
    "SweepResult",
    "OptimizeResult",
    "Model",
    "check",
    "run",
    "sweep",
    "optimize",
    "__version__",
]
__version__ = _native.__version__


class Diagnostic:
    """One problem found in a study or model: a stable ``code`` (``E0301``), ``severity``
    (``"error"`` or ``"warning"``), ``message``, where it points (``file``, 1-based ``line``
    and ``column``; None when it points nowhere), ``label``, ``hint``, and ``rendered``, the
    text ``rdaa check`` prints for it."""

    __slots__ = ("code", "severity", "message", "file", "line", "column", "label", "hint", "rendered")

    def __init__(self, fields: dict):
        for k in self.__slots__:
            setattr(self, k, fields.get(k))

    def __repr__(self) -> str:
        where = f" at {self.file}:{self.line}:{self.column}" if self.file else ""
        return f"<Diagnostic {self.severity}[{self.code}]{where}: {self.message}>"

    def __str__(self) -> str:
        return self.rendered


class StudyError(Exception):
    """A study or model with errors. ``str(e)`` is the rendered text ``rdaa`` prints;
    ``e.diagnostics`` holds the :class:`Diagnostic` objects (empty when the error is only a
    message, such as a file that defines no study, or for :class:`Model`, no model). When a run itself failed (an output
    that is not finite), ``e.result`` holds the tables it computed, as ``rdaa run`` still
    writes them; otherwise it is None."""

    def __init__(self, rendered: str, diagnostics=(), result=None):
        super().__init__(rendered)
        self.diagnostics = list(diagnostics)
        self.result = result


def _study_error(native_error, result=None) -> StudyError:
    rendered, diags = native_error.args[0], native_error.args[1]
    return StudyError(rendered, [Diagnostic(d) for d in diags], result)


def _paths(models):
    if models is None:
        return None
    if isinstance(models, (str, _os.PathLike)):
        models = [models]
    return [_os.fspath(m) for m in models]


def check(path, models=None, study=None) -> list:
    """Checks a study, model or mission file as ``rdaa check`` does and returns every
    :class:`Diagnostic` found (errors and warnings; an empty list when the file is clean).
    ``models`` is a folder, or a list of folders, of model modules searched first; ``study``
    names the study when the file defines several (``rdaa check --study``)."""
    return [Diagnostic(d) for d in _native.check(_os.fspath(path), _paths(models), study)]


def _column(values):
    """A column as a numpy array when numpy is importable (numbers as float64 or int64,
    text as objects), else the list itself."""
    try:
        import numpy as np
    except ImportError:
        return values
    return np.asarray(values, dtype=object if any(isinstance(v, str) for v in values) else None)


def _blanks_as_nan(values):
    """A numeric column with empty cells (a quantity that does not apply to a row, written
    as an empty CSV cell) holds NaN there, so it stays a column of numbers."""
    if "" not in values:
        return values
    rest = [v for v in values if v != ""]
    if rest and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in rest):
        return [float("nan") if v == "" else float(v) for v in values]
    return values


def _table(t: dict):
    cols = {k: _blanks_as_nan(v) for k, v in zip(t["columns"], t["values"])}
    try:
        import pandas as pd
    except ImportError:
        return {k: _column(v) for k, v in cols.items()}
    return pd.DataFrame(cols, columns=t["columns"])


class Result:
    """What :func:`run` returns: ``legs`` and ``missions``, the tables ``rdaa run --out``
    writes (pandas DataFrames when pandas is importable, else dicts of numpy arrays, or of
    lists without numpy), and ``units``: the unit of every column of both (``""`` for text
    and pure numbers), e.g. ``result.units["P_W"] == "W"``."""

    def __init__(self, native: dict):
        self.study = native["study"]
        self.title = native["title"]
        self.legs = _table(native["legs"])
        self.missions = _table(native["missions"])
        self.legs_units = dict(zip(native["legs"]["columns"], native["legs"]["units"]))
        self.missions_units = dict(zip(native["missions"]["columns"], native["missions"]["units"]))
        self.units = {**self.missions_units, **self.legs_units}

    def __repr__(self) -> str:
        return f"<rdaa.Result study {self.study!r}: {len(self.legs)} legs, {len(self.missions)} missions>"


def run(path, threads=None, models=None, study=None) -> Result:
    """Runs the study in ``path`` as ``rdaa run`` does (load, check, plan, execute) and
    returns a :class:`Result`. A study with errors raises :class:`StudyError`. ``threads``
    is the number of worker threads (default: all cores); the results do not depend on it.
    ``study`` names the study when the file defines several (``rdaa run --study``). The GIL
    is released while the study runs."""
    try:
        native = _native.run(_os.fspath(path), threads, _paths(models), study)
    except _native.NativeStudyError as e:
        raise _study_error(e) from None
    result = Result(native)
    if native["faults"]:
        raise StudyError(native["faults_rendered"], [Diagnostic(d) for d in native["faults"]], result)
    return result


def _read_csv(path):
    """A CSV file of rdaa's as a DataFrame (exact floats: rdaa writes shortest round-trip
    text), else a dict of numpy arrays, else of lists."""
    try:
        import pandas as pd
    except ImportError:
        pass
    else:
        # pandas before 3 parses floats exactly only when asked to; 3 does by default.
        exact = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
        return pd.read_csv(path, keep_default_na=False, na_values=[""], **exact)
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]

    def value(cell):
        for kind in (int, float):
            try:
                return kind(cell)
            except ValueError:
                pass
        return {"true": True, "false": False}.get(cell, cell)

    columns = {h: [value(r[i]) for r in rows] for i, h in enumerate(header)}
    return {k: _column(_blanks_as_nan(v)) for k, v in columns.items()}


class SweepResult:
    """What :func:`sweep` returns: ``points`` and ``ranking``, the tables of ``points.csv``
    and ``ranking.csv`` read back exactly, ``units`` of their columns, ``folder`` where the
    files are, and ``points_total`` / ``evaluated``."""

    def __init__(self, folder, total, evaluated, columns, units):
        self.folder = folder
        self.points_total = total
        self.evaluated = evaluated
        self.units = dict(zip(columns, units))
        self.points = _read_csv(_os.path.join(folder, "points.csv"))
        self.ranking = _read_csv(_os.path.join(folder, "ranking.csv"))

    def __repr__(self) -> str:
        return f"<rdaa.SweepResult {self.evaluated} of {self.points_total} points in {self.folder}>"


def sweep(path, out=None, limit=None, threads=None, models=None, force=False, sweep=None) -> SweepResult:
    """Runs the sweep of ``path`` as ``rdaa sweep --out OUT [--limit N]`` does and returns a
    :class:`SweepResult` with its tables; ``sweep`` names the sweep when the file defines
    several (``rdaa sweep --sweep``). ``out`` is the folder for points.csv, ranking.csv
    and sweep.json (default: a new temporary folder); an existing points.csv there is
    refused unless ``force``. The GIL is released while it runs; Ctrl-C (KeyboardInterrupt,
    also in Jupyter) stops it after the current wave and leaves a valid partial points.csv
    that ``rdaa sweep --resume`` finishes. The results do not depend on ``threads``."""
    if out is None:
        import tempfile

        out = tempfile.mkdtemp(prefix="rdaa-sweep-")
    out = _os.fspath(out)
    try:
        total, evaluated, complete, columns, units = _native.sweep(_os.fspath(path), out, limit, threads, _paths(models), force, sweep)
    except _native.NativeStudyError as e:
        raise _study_error(e) from None
    if not complete:
        raise RuntimeError(f"the sweep stopped early; {out}/points.csv holds a valid partial result")
    return SweepResult(out, total, evaluated, columns, units)


class OptimizeResult:
    """What :func:`optimize` returns: ``optimum`` (the best feasible design: one row, or
    none when no design tried is feasible) and ``trace`` (every evaluation, with the
    ``search`` it belongs to, 0 for the starting sample), the tables of ``optimum.csv`` and
    ``trace.csv`` with the same values, bit for bit; ``units`` of their columns;
    ``manifest``, the content of ``optimize.json`` (options, seed, searches and how each
    stopped); ``best``, the evaluation number of the optimum or None; ``report``, the text
    ``rdaa optimize`` prints; and ``files``, the paths written (None without ``out``)."""

    def __init__(self, native: dict):
        self.optimum = _table(native["optimum"])
        self.trace = _table(native["trace"])
        self.units = dict(zip(native["trace"]["columns"], native["trace"]["units"]))
        self.manifest = _json.loads(native["manifest"])
        self.best = self.manifest["best"]
        self.evaluations = self.manifest["evaluations"]
        self.searches = self.manifest["searches"]
        self.report = native["report"]
        self.files = native["files"]

    def __repr__(self) -> str:
        best = "no feasible design" if self.best is None else f"best evaluation {self.best}"
        return f"<rdaa.OptimizeResult {self.manifest['sweep']!r}: {self.evaluations} evaluations, {best}>"


def optimize(path, out=None, starts=64, searches=3, max_evals=5000, tol=1e-6, seed=None, threads=None, models=None, sweep=None) -> OptimizeResult:
    """Searches the design space of the sweep in ``path`` for the feasible design of least
    cost, as ``rdaa optimize`` does, with the same options and defaults: ``starts`` Latin
    hypercube designs, then ``searches`` pattern searches from the best feasible ones, in
    ``max_evals`` evaluations at most (the starts included), down to a poll step of ``tol``
    of each range; ``seed`` of the starting sample (default: the sweep's, else 1);
    ``sweep`` names the sweep when the file defines several. Returns an
    :class:`OptimizeResult`. Nothing is written unless ``out`` names a folder, which then
    gets ``optimum.csv``, ``trace.csv`` and ``optimize.json``, the bytes ``rdaa optimize
    --out`` writes. The GIL is released while it runs; Ctrl-C (KeyboardInterrupt, also in
    Jupyter) ends it within a moment and writes nothing. The results do not depend on
    ``threads``."""
    out = None if out is None else _os.fspath(out)
    try:
        native = _native.optimize(_os.fspath(path), out, starts, searches, max_evals, tol, seed, threads, _paths(models), sweep)
    except _native.NativeStudyError as e:
        raise _study_error(e) from None
    return OptimizeResult(native)


class Port:
    """An input or output of a model: ``name``, ``unit`` as declared, ``dimension`` in SI
    base units, and for inputs whether it has a default."""

    __slots__ = ("name", "unit", "dimension", "scale", "offset", "has_default", "fixed")

    def __init__(self, t):
        self.name, self.unit, self.dimension, self.scale, self.offset, self.has_default, self.fixed = t

    def __repr__(self) -> str:
        d = " (has a default)" if self.has_default else ""
        return f"<{self.name}: {self.unit}{d}>"


class Model:
    """A model module, e.g. ``rdaa.Model("rotor.forward_flight")``, callable on numbers or
    numpy arrays (broadcast together)::

        m = rdaa.Model("hover.momentum")
        out = m(thrust=np.linspace(10, 40, 1000), rho=1.225, radius=(190, "mm"))
        out["power"]  # W, an array of 1000

    Plain numbers and arrays are **SI** (N, m, kg/m^3, m/s). A ``(value, "unit")`` pair
    (value a number or an array) or a string such as ``"25.2 N"`` or ``"15 degC"`` is
    converted to SI, and a unit of the wrong dimension raises ValueError. Inputs with a
    default may be left out. The call returns a dict of outputs **in SI**: floats when
    every input is a number, else arrays of the broadcast shape. After them comes one entry
    per requirement of the module (``require NAME: COND``), keyed ``"require.NAME"`` as in
    ``rdaa eval --csv`` (a nested model's named by its stage, ``"require.front.thrust_limit"``):
    True where it holds, False where it fails (a bool, or a bool array of the same shape).
    It runs the compiled model through the batched lanes of ``rdaa eval --csv``, giving the
    same bits, with the GIL released. ``inputs`` and ``outputs`` map each name to its
    :class:`Port` (its unit)."""

    def __init__(self, module: str, models=None):
        try:
            self._native = _native.NativeModel(_os.fspath(module), _paths(models))
        except _native.NativeStudyError as e:
            raise _study_error(e) from None
        self.id = self._native.id()
        self.title = self._native.title()
        self.inputs = {p[0]: Port(p) for p in self._native.inputs()}
        self.outputs = {p[0]: Port(p) for p in self._native.outputs()}

    def __repr__(self) -> str:
        ins = ", ".join(f"{p.name}: {p.unit}" for p in self.inputs.values())
        outs = ", ".join(f"{p.name}: {p.unit}" for p in self.outputs.values())
        return f"<rdaa.Model {self.id}({ins}) -> ({outs})>"

    def _si(self, name, value):
        """The value in SI: a float, or a float64 array."""
        if isinstance(value, str):
            return self._native.si_of_text(name, value)
        if isinstance(value, tuple):
            if len(value) != 2 or not isinstance(value[1], str):
                raise TypeError(f"input `{name}`: a pair is (value, \"unit\"), e.g. (25.2, \"N\")")
            scale, offset = self._native.unit_for(name, value[1])
            v = value[0]
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                return float(v) * scale + offset
            import numpy as np

            return np.asarray(v, dtype=np.float64) * scale + offset
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        try:
            import numpy as np
        except ImportError:
            raise TypeError(f"input `{name}`: arrays need numpy; give a number, a (value, \"unit\") pair or a string") from None
        a = np.asarray(value, dtype=np.float64)
        return float(a) if a.ndim == 0 else a

    def __call__(self, **inputs):
        si = {k: self._si(k, v) for k, v in inputs.items()}
        fixed = [(k, v) for k, v in si.items() if isinstance(v, float)]
        arrays = {k: v for k, v in si.items() if not isinstance(v, float)}
        if not arrays:
            names, required, cols = self._native.evaluate(fixed, [], 1)
            values = [_array.array("d", c)[0] for c in cols]
            out = dict(zip(names, values))
            out.update((f"require.{r}", v != 0.0) for r, v in zip(required, values[len(names) :]))
            return out
        import numpy as np

        shaped = np.broadcast_arrays(*arrays.values())
        shape = shaped[0].shape
        rows = [(k, np.ascontiguousarray(a, dtype=np.float64).tobytes()) for k, a in zip(arrays, shaped)]
        names, required, cols = self._native.evaluate(fixed, rows, int(np.prod(shape, dtype=np.int64)))
        values = [np.frombuffer(c, dtype=np.float64).reshape(shape) for c in cols]
        out = {n: v.copy() for n, v in zip(names, values)}
        out.update((f"require.{r}", v != 0.0) for r, v in zip(required, values[len(names) :]))
        return out
