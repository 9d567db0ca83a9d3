"""The global memory seen from a member: :class:`CoreMemory` calls /rats_core/memory/* (rospy)."""
import json
import threading

import rospy
from rats_msgs.error_codes import ErrorCode
from rats_msgs.srv import MemoryDelete, MemoryGet, MemoryList, MemorySet

from rats import names
from rats.errors import RatsError
from rats.memory import decode_value


class CoreMemory:
    """The global memory through /rats_core/memory/* (clear RatsError when there is no core)."""

    def __init__(self, timeout=2.0):
        self.timeout = timeout
        self._proxies = {}
        self._types = {"get": (names.MEMORY_GET, MemoryGet), "set": (names.MEMORY_SET, MemorySet),
                       "delete": (names.MEMORY_DELETE, MemoryDelete), "list": (names.MEMORY_LIST, MemoryList)}
        self._lock = threading.Lock()

    def _proxy(self, op):
        name, typ = self._types[op]
        with self._lock:
            p = self._proxies.get(op)
            if p is None:
                p = self._proxies[op] = rospy.ServiceProxy(name, typ)
        return p

    def _call(self, op, **req):
        name = self._types[op][0]
        try:
            rospy.wait_for_service(name, timeout=self.timeout)
        except rospy.ROSException:
            raise RatsError(ErrorCode.MEMBER_LOST, "global memory unavailable: no RATS core serves %s" % name)
        try:
            resp = self._proxy(op)(**req)
        except (rospy.ServiceException, OSError) as e:
            raise RatsError(ErrorCode.MEMBER_LOST, "global memory unavailable (%s): %s" % (name, e))
        if resp.error_code:
            raise RatsError(resp.error_code, resp.error_message)
        return resp

    _MISSING = object()

    def get(self, path, default=_MISSING):
        try:
            resp = self._call("get", path=path)
        except RatsError as e:
            if e.code == ErrorCode.MISSING_PARAM and default is not CoreMemory._MISSING:
                return default
            raise
        return decode_value(resp.json, path)

    def set(self, path, value):
        try:
            text = json.dumps(value, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise RatsError(ErrorCode.SCHEMA, "value for %r is not JSON: %s" % (path, e))
        self._call("set", path=path, json=text)

    def delete(self, path):
        self._call("delete", path=path)

    def list(self, prefix=""):
        return list(self._call("list", path=prefix).paths)
