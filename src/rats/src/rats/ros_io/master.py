"""Who is alive, asked of the ROS master and of a node's XML-RPC server (rosgraph, rospy), and
the duplicate-id check a member and the core run before ``init_node``.

* :func:`node_uri`, :func:`node_alive` — the running ``/<node>``'s URI / whether it answers (bounded).
* :func:`id_in_use` — why a member id is taken (the master and the core), "" if it is free.
"""
import json
import xmlrpc.client

import rosgraph
import rospy
from rats_msgs.error_codes import ErrorCode
from rats_msgs.srv import Register

from rats import names
from rats.errors import RatsError


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a socket timeout for this connection only (socket.setdefaulttimeout
    would change every socket the process opens meanwhile, rospy's included)."""

    def __init__(self, timeout):
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def _proxy(uri, timeout):
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))


def _ping_node(uri, timeout=1.0):
    """True if the node's XML-RPC server at ``uri`` answers getPid within ``timeout`` s."""
    try:
        code, _msg, _pid = _proxy(uri, timeout).getPid("/rats_id_check")
        return code == 1
    except (OSError, xmlrpc.client.Error, ValueError):
        return False


def node_uri(node_name, caller_id, timeout=1.0):
    """The XML-RPC URI of the running ``/<node_name>`` (the master knows it and it answers), else
    None; each call is bounded by ``timeout`` s (a master behind a dead link must not block)."""
    try:
        code, _msg, uri = _proxy(rosgraph.get_master_uri(), timeout).lookupNode(caller_id, "/" + node_name)
    except (OSError, xmlrpc.client.Error, ValueError):
        return None
    return uri if code == 1 and _ping_node(uri, timeout) else None


def node_alive(node_name, caller_id, timeout=1.0):
    """True if the master knows ``/<node_name>`` and its XML-RPC server answers (bounded)."""
    return node_uri(node_name, caller_id, timeout) is not None


def id_in_use(member_id, check_core=True, timeout=2.0):
    """Why ``member_id`` is taken (str), or "" if free. Asks the master and the core.

    Must run BEFORE rospy.init_node: a new node with the same name would make the master shut
    the older one down (SPEC §4).
    """
    master = rosgraph.Master("/rats_id_check")
    try:
        uri = master.lookupNode("/" + member_id)
    except rosgraph.MasterError:
        uri = None
    except (OSError, xmlrpc.client.Error) as e:
        raise RatsError(ErrorCode.HARDWARE, "ROS master %s unreachable: %s" % (rosgraph.get_master_uri(), e))
    if uri and _ping_node(uri, timeout / 2):
        return "a node /%s is running at %s" % (member_id, uri)
    if check_core:
        try:
            svc_uri = master.lookupService(names.REGISTER)
        except (rosgraph.MasterError, OSError, xmlrpc.client.Error):
            svc_uri = None
        if svc_uri:
            try:
                proxy = rospy.ServiceProxy(names.REGISTER, Register)
                resp = proxy(member_id=member_id, json=json.dumps({"member_id": member_id, "check_only": True}))
                if resp.error_code == ErrorCode.BUSY:
                    return "the core says: %s" % resp.error_message
            except Exception:  # a core that cannot answer cannot object
                pass
    return ""
