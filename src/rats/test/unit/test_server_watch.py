"""rats.server_watch.ServerWatch: when a goal's server counts as lost (no master: the master's answer
and the result link are injected).

CI found the case this guards (issue 12): rats_core was SIGKILLed and restarted so fast that the
operator's result link was back, from the new process, before the client looked; the old rule
("link down for 1 s, then ask the master") never fired and run_task's caller waited forever."""
from rats.server_watch import ServerWatch

OLD, NEW = "http://host:40001/", "http://host:40002/"


class Master:
    def __init__(self, uri):
        self.uri = uri
        self.asked = 0

    def __call__(self, node):
        assert node == "rats_core"
        self.asked += 1
        return self.uri


def test_link_back_from_another_process_is_lost_at_once_without_asking_the_master():
    master = Master(NEW)
    w = ServerWatch("rats_core", OLD, master, gone_s=1.0)
    assert w.lost(0.0, True, OLD) is None
    assert w.lost(0.1, False, "") is None          # killed: the link is down ...
    why = w.lost(0.3, True, NEW)                    # ... and back from the restarted core in 0.2 s
    assert why is not None and "restarted" in why and "rats_core" in why
    assert master.asked == 0


def test_link_down_long_enough_and_node_gone():
    master = Master(None)
    w = ServerWatch("rats_core", OLD, master, gone_s=1.0)
    assert w.lost(0.0, False, "") is None
    assert w.lost(0.9, False, "") is None and master.asked == 0
    why = w.lost(1.0, False, "")
    assert why is not None and "gone" in why and master.asked == 1


def test_link_down_and_master_names_another_process():
    w = ServerWatch("rats_core", OLD, Master(NEW), gone_s=1.0)
    w.lost(0.0, False, "")
    assert "restarted" in w.lost(1.5, False, "")


def test_cut_link_to_the_same_process_keeps_waiting_and_asks_once_per_period():
    master = Master(OLD)                            # the node still runs: only the link is cut
    w = ServerWatch("rats_core", OLD, master, gone_s=1.0)
    for i in range(50):                             # 5 s of 0.1 s polls
        assert w.lost(i * 0.1, False, "") is None
    assert 4 <= master.asked <= 5
    assert w.lost(5.0, True, OLD) is None           # the link comes back to the same process


def test_unknown_first_uri_is_learnt_from_the_link():
    w = ServerWatch("rats_core", "", Master(OLD), gone_s=1.0)
    assert w.lost(0.0, True, OLD) is None
    assert "restarted" in w.lost(0.5, True, NEW)


def test_no_node_name_never_lost():
    w = ServerWatch("", OLD, Master(None), gone_s=1.0)
    assert w.lost(0.0, False, "") is None and w.lost(10.0, True, NEW) is None
