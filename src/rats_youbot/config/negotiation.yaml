# The handover-point negotiation's own constants (rats_youbot.negotiation.NEGOTIATION_DEFAULTS is
# read from this file and config/handover.yaml): no node reads them as ~params; its rule, tau,
# standoff, min_distance, reach_margin and max_rounds are the handover step's (config/handover.yaml:
# rats_core's ~handover/<key>), and the step sets receiver per handover.
pitch_deg: [-45.0, 75.0, 5.0] # deg: min, max, step of the fixed arm's approach pitch (down > 0)
s_range: [0.15, 0.60]         # m: fixed tool point's horizontal distance from its base
z_range: [0.05, 0.45]         # m: fixed tool point's height above its own base
grid: 0.01                    # m, grid step of s, z and of the mobile arm's reach scan
margin: 0.01                  # m, a proposal's neighbours this far (s, z; mobile distance) are reachable too
max_distance: 1.50            # m, farthest the mobile arm may stand
thesis_min_distance: 0.45     # m, thesis rule: below this back off by 10 %
mobile_reach: 0.70            # m, the reach scan of the mobile arm covers 0 .. this
receiver: null                # (arm) fixed | mobile | null: that arm must also reach its pose with T_τ on the other side (the receiver's grasp follows the giver's off-centre grasp, whose side is known only once the giver moves)
