"""Global memory (paths, persistence across a reload) and {"$ref"} resolution / write-back."""
import json
import os

import pytest

from rats import RatsError
from rats.action import find_refs, resolve_refs, write_back
from rats.memory import DictMemory, MemoryStore
from rats_msgs.error_codes import ErrorCode

ERASER = {"color": {"hsv_min": [330, 0.4, 0.4], "hsv_max": [20, 1, 1]}, "size": [0.06, 0.018, 0.012]}


def test_get_set_delete_list(tmp_path):
    m = MemoryStore(str(tmp_path / "m.json"))
    m.set("objects/eraser", ERASER)
    m.set("objects/eraser/position", {"frame": "map", "xyz": [1, 2, 0], "yaw": 0.1, "stamp": 1.0, "source": "hawk"})
    assert m.get("objects/eraser/size") == [0.06, 0.018, 0.012]
    assert m.get("objects/eraser/color/hsv_min") == [330, 0.4, 0.4]
    assert m.list("objects") == ["objects/eraser/color/hsv_max", "objects/eraser/color/hsv_min",
                                 "objects/eraser/position/frame", "objects/eraser/position/source",
                                 "objects/eraser/position/stamp", "objects/eraser/position/xyz",
                                 "objects/eraser/position/yaw", "objects/eraser/size"]
    assert m.list("nothing") == []
    m.delete("objects/eraser/position")
    assert m.get("objects/eraser/position", None) is None
    with pytest.raises(RatsError) as e:
        m.get("objects/eraser/position")
    assert e.value.code == ErrorCode.MISSING_PARAM
    with pytest.raises(RatsError) as e:
        m.delete("objects/none")
    assert e.value.code == ErrorCode.MISSING_PARAM


@pytest.mark.parametrize("path", ["", "/a", "a/", "A", "a//b", "a/b c", "../etc", "a/../b", 3])
def test_bad_paths_refused(path):
    with pytest.raises(RatsError) as e:
        DictMemory().set(path, 1)
    assert e.value.code == ErrorCode.SCHEMA


def test_persisted_atomically_and_survives_reload(tmp_path):
    f = tmp_path / "sub" / "memory.json"
    changes = []
    m = MemoryStore(str(f), on_change=lambda op, p, v: changes.append((op, p)))
    m.set("objects/eraser", ERASER)
    m.set("count", 3)
    m.delete("count")
    assert changes == [("set", "objects/eraser"), ("set", "count"), ("delete", "count")]
    assert json.loads(f.read_text()) == {"objects": {"eraser": ERASER}}
    assert [p for p in os.listdir(f.parent) if p.endswith(".tmp")] == []
    again = MemoryStore(str(f))        # "core restart"
    assert again.get("objects/eraser") == ERASER
    assert again.get("count", "gone") == "gone"


def test_write_that_cannot_be_persisted_is_refused_and_rolled_back(tmp_path):
    m = MemoryStore(str(tmp_path / "m.json"))
    m.set("objects/eraser", ERASER)
    (tmp_path / "blocker").write_text("a file, not a directory")
    m.path = str(tmp_path / "blocker" / "m.json")        # the disk refuses every write now
    for write in (lambda: m.set("objects/eraser/size", [1, 1, 1]), lambda: m.delete("objects/eraser")):
        with pytest.raises(RatsError) as e:
            write()
        assert e.value.code == ErrorCode.HARDWARE and "not persisted" in e.value.message
        assert m.get("objects/eraser") == ERASER        # nothing unacknowledged is kept


def test_corrupt_file_is_moved_aside(tmp_path):
    f = tmp_path / "memory.json"
    f.write_text("{not json")
    m = MemoryStore(str(f))
    assert m.snapshot() == {}
    assert "unreadable" in m.load_warning
    assert (tmp_path / "memory.json.corrupt").exists()


def test_unserialisable_value_refused():
    with pytest.raises(RatsError) as e:
        DictMemory().set("a", float("nan"))
    assert e.value.code == ErrorCode.SCHEMA


def test_refs_resolved_anywhere_and_written_back():
    mem = DictMemory({"objects/eraser": ERASER, "poses/candle": [1, 2, 3]})
    params = {"object": {"$ref": "objects/eraser"}, "plan": [{"pose": {"$ref": "poses/candle"}}],
              "opt": {"$ref": "objects/none", "default": 7}, "plain": {"ref": "x"}}
    assert [p for _, p in find_refs(params)] == ["objects/eraser", "objects/none", "poses/candle"]
    resolved, refs = resolve_refs(params, mem)
    assert resolved["object"] == ERASER and resolved["plan"][0]["pose"] == [1, 2, 3]
    assert resolved["opt"] == 7 and resolved["plain"] == {"ref": "x"}
    assert params["object"] == {"$ref": "objects/eraser"}     # the goal is untouched
    resolved["object"]["size"] = [0.07, 0.02, 0.01]
    written = write_back(resolved, refs, mem)
    assert written == ["objects/eraser"]
    assert mem.get("objects/eraser/size") == [0.07, 0.02, 0.01]
    assert mem.get("poses/candle") == [1, 2, 3]


def test_missing_ref_names_it():
    with pytest.raises(RatsError) as e:
        resolve_refs({"o": {"$ref": "objects/ghost"}}, DictMemory())
    assert e.value.code == ErrorCode.MISSING_PARAM
    assert "objects/ghost" in e.value.message
