# nodes/toy_member: the example member's ~params (rats.toy.TOY_DEFAULTS is read from this file).
cost_scale: 1.0               # (factor) its bids and its sleep's cost scale with it
