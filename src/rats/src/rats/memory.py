"""The global memory (SPEC §4, §10): a JSON tree addressed by paths, no ROS.

Paths match ``[a-z0-9_]+(/[a-z0-9_]+)*``. ``set("objects/eraser/size", [0.06, 0.018, 0.012])``
creates the intermediate objects; ``get("objects/eraser")`` returns the whole subtree;
``list("objects")`` the leaf paths below a prefix (a leaf is any value that is not an object
whose keys are all path segments). :class:`MemoryStore` is what the core owns: with a ``path``
every acknowledged change is written atomically (temp file + fsync + rename) before the call
returns, so a crash loses nothing that was acknowledged.
"""
import copy
import json
import os
import re
import tempfile
import threading

from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from rats.protocol import decode_json

PATH_RE = re.compile(r"^[a-z0-9_]+(/[a-z0-9_]+)*$")
_SEGMENT_RE = re.compile(r"^[a-z0-9_]+$")
_MISSING = object()


def check_path(path, allow_root=False):
    """Return the path's segments; RatsError(SCHEMA) if it is not a valid memory path."""
    if allow_root and path in ("", "/"):
        return []
    if not isinstance(path, str) or not PATH_RE.match(path):
        raise RatsError(ErrorCode.SCHEMA, "invalid memory path %r: must match [a-z0-9_]+(/[a-z0-9_]+)*" % (path,))
    return path.split("/")


def _is_branch(value):
    return isinstance(value, dict) and value and all(_SEGMENT_RE.match(k) for k in value)


def leaf_paths(tree, prefix=""):
    """All leaf paths of a JSON tree (sorted)."""
    out = []
    stack = [(prefix, tree)]
    while stack:
        p, v = stack.pop()
        if _is_branch(v):
            for k, sub in v.items():
                stack.append(((p + "/" + k) if p else k, sub))
        elif p:
            out.append(p)
    return sorted(out)


class MemoryStore:
    """Thread-safe JSON tree with optional atomic persistence to ``path``.

    ``on_change(op, path, value)`` (optional) is called after every acknowledged write
    (op ``"set"`` or ``"delete"``), e.g. to publish ``/rats_core/memory/changes``.
    """

    def __init__(self, path=None, on_change=None):
        self.path = path
        self.on_change = on_change
        self._lock = threading.RLock()
        self._tree = {}
        self.load_warning = ""
        if path:
            self._load()

    # ---- persistence ------------------------------------------------------------------------
    def _load(self):
        if not os.path.exists(self.path):
            return
        try:
            with open(self.path, encoding="utf-8") as f:
                data = json.load(f)
            if not isinstance(data, dict):
                raise ValueError("top level is not an object")
            self._tree = data
        except (OSError, ValueError) as e:
            aside = self.path + ".corrupt"
            try:
                os.replace(self.path, aside)
            except OSError:
                pass
            self.load_warning = "memory file %s unreadable (%s); moved to %s, starting empty" % (self.path, e, aside)

    def _persist(self):
        if not self.path:
            return
        directory = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".memory.", suffix=".tmp", dir=directory)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                json.dump(self._tree, f, separators=(",", ":"), sort_keys=True)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
        try:
            dfd = os.open(directory, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
        except OSError:
            pass

    def _node_at(self, segs):
        """The node at the path ``segs`` (not a copy: hold the lock), or _MISSING."""
        node = self._tree
        for s in segs:
            if not (isinstance(node, dict) and s in node):
                return _MISSING
            node = node[s]
        return node

    def _persist_or_roll_back(self, old):
        """Persist the changed tree; on failure restore ``old`` and raise RatsError(HARDWARE)."""
        try:
            self._persist()
        except OSError as e:
            self._tree = old
            raise RatsError(ErrorCode.HARDWARE, "memory not persisted to %s: %s" % (self.path, e))

    # ---- API --------------------------------------------------------------------------------
    def get(self, path, default=_MISSING):
        """The value (a deep copy) at ``path``; ``default`` or RatsError(MISSING_PARAM) if absent."""
        segs = check_path(path, allow_root=True)
        with self._lock:
            node = self._node_at(segs)
            if node is not _MISSING:
                return copy.deepcopy(node)
        if default is not _MISSING:
            return default
        raise RatsError(ErrorCode.MISSING_PARAM, "memory has nothing at %r" % path)

    def set(self, path, value):
        """Store a JSON value at ``path`` (persisted before returning)."""
        segs = check_path(path)
        try:
            value = json.loads(json.dumps(value, allow_nan=False))
        except (TypeError, ValueError) as e:
            raise RatsError(ErrorCode.SCHEMA, "value for %r is not JSON: %s" % (path, e))
        with self._lock:
            old = copy.deepcopy(self._tree)
            node = self._tree
            for s in segs[:-1]:
                nxt = node.get(s)
                if not isinstance(nxt, dict):
                    nxt = {}
                    node[s] = nxt
                node = nxt
            node[segs[-1]] = value
            self._persist_or_roll_back(old)
        if self.on_change:
            self.on_change("set", path, value)

    def delete(self, path):
        """Remove ``path`` (and its subtree); RatsError(MISSING_PARAM) if absent."""
        segs = check_path(path)
        with self._lock:
            parent = self._node_at(segs[:-1])
            if not isinstance(parent, dict) or segs[-1] not in parent:
                raise RatsError(ErrorCode.MISSING_PARAM, "memory has nothing at %r" % path)
            old = copy.deepcopy(self._tree)
            del parent[segs[-1]]
            self._persist_or_roll_back(old)
        if self.on_change:
            self.on_change("delete", path, None)

    def list(self, prefix=""):
        """Leaf paths under ``prefix`` ("" = all), sorted; [] if nothing is there."""
        segs = check_path(prefix, allow_root=True)
        with self._lock:
            node = self._node_at(segs)
            if node is _MISSING:
                return []
            if not _is_branch(node):
                return [prefix] if segs else []
            return leaf_paths(node, "/".join(segs))

    def snapshot(self):
        with self._lock:
            return copy.deepcopy(self._tree)


class DictMemory(MemoryStore):
    """An in-process memory (no file): for unit tests and a member running without a core."""

    def __init__(self, initial=None, on_change=None):
        super().__init__(None, on_change)
        for path, value in (initial or {}).items():
            if path in ("", "/"):
                self._tree = json.loads(json.dumps(value))
            else:
                self.set(path, value)


class UnavailableMemory:
    """Memory of a member that has no core: every call fails with a clear RatsError."""

    def __init__(self, why="no RATS core (/rats_core) is running: the global memory is unavailable"):
        self.why = why

    def _fail(self, *_a, **_k):
        raise RatsError(ErrorCode.MEMBER_LOST, self.why)

    get = set = delete = list = _fail


def decode_value(text, path=""):
    """JSON text of a memory value → value (RATS limits apply)."""
    return decode_json(text, "memory value %s" % path)
