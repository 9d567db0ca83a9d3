"""When a goal's server counts as lost, while the goal waits (ROS-free; the master's answer and
the result link are injected: :class:`rats.ros_io.client.RatsClient` asks, the unit tests fake).
"""

SERVER_GONE_S = 1.0  # s wall without the server's result link before we ask whether its node still runs


class ServerWatch:
    """Tells, while a goal waits, whether the process it went to is gone (ROS-free; I/O injected).

    ``node``: the serving node's name ('' → never lost); ``served_by``: the XML-RPC URI of the
    process whose result link carried the goal; ``node_uri(node)``: the URI the master has for
    the node now (None: none answers). Lost when the result link now comes from another process
    (restarted — even one so quick that the link was back before we looked), or when the link has
    been down for ``gone_s`` and the node no longer answers or answers from another URI. A link
    that is only slow or cut, to the same process, is not lost (the member's heartbeat tells).
    """

    def __init__(self, node, served_by, node_uri, gone_s=SERVER_GONE_S):
        self.node = node
        self.served_by = served_by or ""
        self._node_uri = node_uri
        self.gone_s = gone_s
        self._gone_since = None

    def lost(self, now, connected, current_uri):
        """None while the goal's process may still answer, else why it cannot ('is gone', ...)."""
        if not self.node:
            return None
        if current_uri and not self.served_by:
            self.served_by = current_uri
        if connected and current_uri and current_uri != self.served_by:
            return "the node /%s was restarted" % self.node
        if connected:
            self._gone_since = None
            return None
        if self._gone_since is None:
            self._gone_since = now
        if now - self._gone_since < self.gone_s:
            return None
        self._gone_since = now     # ask the master at most once per gone_s
        uri = self._node_uri(self.node)
        if uri is None:
            return "the node /%s is gone" % self.node
        if self.served_by and uri != self.served_by:
            return "the node /%s was restarted" % self.node
        return None
