"""semform: semantic freeform feature modelling, from Python.

One :class:`Model` is one modelling session in memory, with the incremental
pipeline behind it: an edit re-solves, re-samples and re-checks only the
features it touches, so a parameter study costs milliseconds per step rather
than a fresh ``semform`` run. The dicts are the CLI's ``--json`` documents
(made by the same code); voxel data come as numpy arrays.

    >>> import semform
    >>> m = semform.Model.load("examples/freeform_boss.json")
    >>> m.check()["valid"]
    True
    >>> r = m.apply([{"op": "modify", "feature": "hole", "params": {"depth": 8}}])
    >>> r["committed"], m.revision
    (1, 1)

Errors: :class:`InputError` (a ``ValueError``) for bad documents, operations
and arguments, its message as the CLI's (file and JSON pointer);
:class:`FileNotFoundInputError` (also a ``FileNotFoundError``) for a model
file that does not exist; :class:`InternalError` for a defect in semform.
"""

import json as _json
import math as _math
import os as _os

from . import _semform

InputError = _semform.InputError
FileNotFoundInputError = _semform.FileNotFoundInputError
InternalError = _semform.InternalError

__all__ = ["Model", "InputError", "FileNotFoundInputError", "InternalError"]
__version__ = "0.1.0"


def _plain(value, name, pointer=""):
    """``value`` as plain JSON values: numpy scalars and arrays (what a
    script computing dimensions holds) become Python numbers and lists. A
    value that is no JSON value, or a number that is not finite, raises
    InputError naming its JSON pointer in ``name``."""
    where = "%s#%s" % (name, pointer or "/")
    if isinstance(value, dict):
        out = {}
        for key, v in value.items():
            if not isinstance(key, str):
                raise InputError("%s: a key must be a string, got %r" % (where, key))
            out[key] = _plain(v, name, pointer + "/" + key.replace("~", "~0").replace("/", "~1"))
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v, name, "%s/%d" % (pointer, i)) for i, v in enumerate(value)]
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not _math.isfinite(value):
            raise InputError("%s: %r is not a finite number" % (where, float(value)))
        return float(value)
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        return _plain(value.tolist(), name, pointer)  # numpy.int64, numpy.float32, numpy.ndarray, numpy.bool_
    raise InputError("%s: a %s is not a JSON value" % (where, type(value).__name__))


class Model:
    """A semform model and its editing session (PYTHON.md).

    Create one with :meth:`load` or :meth:`from_dict`. Methods that compute
    release the GIL; one Model is not meant to be shared between threads
    (calls from several threads are serialised, not run together).
    """

    __slots__ = ("_s", "_name")

    def __init__(self, *args, **kwargs):
        raise TypeError("use semform.Model.load(path) or semform.Model.from_dict(doc)")

    @classmethod
    def _wrap(cls, session, name):
        m = object.__new__(cls)
        m._s = session
        m._name = name
        return m

    @classmethod
    def load(cls, path, *, voxel_size=None, hints=True, exact_tier=True):
        """Reads a model document (MODEL_FORMAT v1).

        ``voxel_size`` overrides the document's ``sampling.voxel_size`` (as
        ``--voxel-size``); ``hints=False`` skips the recovery-hint search on
        refused edits (as ``--no-hints``). ``exact_tier=False`` samples as
        ``semform check`` does (tessellation error h/20 instead of h/1000):
        several times faster from nothing on freeform features, with overlap
        volumes computed on those coarser tessellations (larger bounds).
        """
        path = _os.fspath(path)
        return cls._wrap(_semform.Session.load(path, voxel_size, hints, exact_tier), path)

    @classmethod
    def from_dict(cls, doc, *, path=None, voxel_size=None, hints=True, exact_tier=True):
        """A model from a document already in memory (a dict as ``document()``
        returns). ``path`` names it in messages and is where its includes
        resolve from (default: ``<dict>`` in the current folder). The other
        options are those of :meth:`load`.
        """
        if not isinstance(doc, dict):
            raise InputError("<dict>#/: expected a model document (a dict), got %s" % type(doc).__name__)
        name = _os.fspath(path) if path is not None else "<dict>"
        text = _json.dumps(_plain(doc, name), allow_nan=False)
        return cls._wrap(_semform.Session.from_json(text, name, voxel_size, hints, exact_tier), name)

    @property
    def features(self):
        """Feature ids in creation order."""
        return self._s.features()

    @property
    def revision(self):
        """Committed operations in the current state's history (undo counts down)."""
        return self._s.revision()

    @property
    def can_undo(self):
        return self._s.can_undo()

    @property
    def can_redo(self):
        return self._s.can_redo()

    @property
    def voxel_size(self):
        """The voxel size the session samples at."""
        return self._s.voxel_size()

    def document(self):
        """The current document as a dict (MODEL_FORMAT)."""
        return _json.loads(self._s.document())

    def solve(self):
        """Every feature solved, as ``semform solve --json``. Raises
        InputError when the document does not solve."""
        return _json.loads(self._s.solve())

    def check(self):
        """Validity maintenance on the current state, as ``semform check --json``."""
        return _json.loads(self._s.check())

    def cells(self, *, voxel_only=False, measures=False, gap=None):
        """The cellular model and the overlapping pairs, as ``semform cells --json``.
        ``gap=G`` (model units) adds ``contacts`` and ``clearances``, as ``--gap G``."""
        if gap is None:
            return self._s.cells(voxel_only, measures, None)
        g = _plain(gap, "gap")  # numpy scalars too; a number that is not finite is refused there
        if isinstance(g, bool) or not isinstance(g, (int, float)):
            raise InputError("gap: expects a length (model units), got %r" % (gap,))
        return self._s.cells(voxel_only, measures, float(g))  # a length that is not positive: refused by the session's rule

    def apply(self, ops, *, accept=False, keep_going=False, atomic=False):
        """Applies MODEL_FORMAT operations one by one with validity maintenance,
        as ``semform edit --json``: each committed operation advances the model
        (and clears redo); the first refused one leaves it exactly as it was and
        ends the list. ``ops`` may be one operation (a dict) or a list.
        ``accept=True`` keeps invalid (but solvable) states, as ``--accept``;
        ``keep_going=True`` goes on after a refusal from the last valid state,
        as ``--keep-going``. ``results`` in the answer says what became of each.
        ``atomic=True`` applies the whole list as one group, as ``--atomic``:
        checked once at its end, committed or refused whole (parameters tied
        by a relation change together); it is reported as one operation.
        """
        if isinstance(ops, dict):
            ops = [ops]
        if atomic:
            steps = []
            for op in ops:
                if isinstance(op, dict) and op.get("op") == "group" and isinstance(op.get("ops"), list):
                    steps.extend(op["ops"])
                else:
                    steps.append(op)
            ops = [{"op": "group", "ops": steps}]
        text = _json.dumps(_plain(list(ops), "<operations>"), allow_nan=False)
        return _json.loads(self._s.apply(text, accept, keep_going))

    def sweep(self, spec, *, indices=None):
        """The current model at many parameter values, as ``semform sweep
        --json`` (one process; for MPI run the CLI under ``mpirun``, or
        share ``indices`` among mpi4py ranks: examples/mpi4py_sweep.py).
        ``spec`` is the sweep document (a dict, CLI.md): ``{"parameters":
        {"<feature>.<parameter>": {"range": [a, b], "samples": n} |
        {"values": [...]}}, "method": "grid" | "random", "samples": N,
        "seed": S}``. ``indices``: only these samples (increasing), else
        all. The model itself is not changed."""
        text = _json.dumps(_plain(spec, "<sweep>"), allow_nan=False)
        if indices is None:
            chosen = []
        else:
            chosen = []
            for n, i in enumerate(indices):
                v = _plain(i, "indices")
                if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                    raise InputError("indices[%d]: a sample index is a whole number >= 0, got %r" % (n, i))
                chosen.append(v)
            if not chosen:
                raise InputError("indices: name at least one sample (or leave indices out for all)")
        return _json.loads(self._s.sweep(text, chosen))

    def sweep_size(self, spec):
        """How many samples the sweep document ``spec`` describes (read as
        :meth:`sweep` reads it, errors included)."""
        return self._s.sweep_size(_json.dumps(_plain(spec, "<sweep>"), allow_nan=False))

    def undo(self):
        """One committed operation back; False when there is none."""
        return self._s.undo()

    def redo(self):
        """One undone operation forward; False when there is none."""
        return self._s.redo()

    def save(self, path):
        """Writes the current document atomically."""
        self._s.save(_os.fspath(path))

    def export(self, out_dir, *, slices=None):
        """Writes level sets, labels and the boundary mesh as ``semform export``
        (``slices``: 'x', 'y' or 'z' for EXR slices); returns its summary dict."""
        return _json.loads(self._s.export(_os.fspath(out_dir), slices or ""))

    def mesh(self, path, *, size=None, min_angle=25):
        """Writes the volume mesh of the material cells as ``semform mesh``
        (``path`` ending in .msh: Gmsh 4.1, .vtu: VTK XML; ``size``: the target
        edge length, model units, default twice the voxel size; ``min_angle``:
        the surface triangles' smallest angle, degrees, at most 30); returns
        its report dict (subdomains, patches, interfaces, quality)."""
        s = None if size is None else _plain(size, "size")
        a = _plain(min_angle, "min_angle")
        for name, v in (("size", s), ("min_angle", a)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise InputError("%s: expects a number, got %r" % (name, v))
        return _json.loads(self._s.mesh(_os.fspath(path), None if s is None else float(s), float(a)))

    def level_set(self, feature_id):
        """A feature's narrow-band level set as numpy arrays: ``voxel_size``,
        ``origin_index`` (world voxel of element [0, 0, 0]), ``distance``
        (float32, indexed [i, j, k] = x, y, z; negative inside, the background
        ∓``background`` beyond the band), ``face`` (int32 closest B-rep face,
        -1 outside the band) and ``faces`` (the face names)."""
        return self._s.level_set(feature_id)

    def labels(self):
        """The cellular model's label grid: ``voxel_size``, ``origin_index``,
        ``grid`` (int32 owner-list ids, indexed [i, j, k]) and ``owner_lists``
        (feature ids per owner-list id; 0 is the empty list)."""
        return self._s.labels()

    def __repr__(self):
        n = len(self.features)
        return "<semform.Model %r: %d feature%s, revision %d, voxel size %g>" % (
            self._name, n, "" if n == 1 else "s", self.revision, self.voxel_size)
