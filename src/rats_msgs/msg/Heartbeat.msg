# Published on /rats/heartbeat at 1 Hz by every member (wall time); silent for 5 s = lost.
time stamp
string member_id
string epoch            # the core epoch the member registered under ("" = not registered)
string state            # "idle", "busy", "safe", ...
