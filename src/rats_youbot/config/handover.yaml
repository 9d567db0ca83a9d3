# The youBot handover step's parameters (rats_youbot.handover_core in rats_core): every key, default
# and unit (the declaration: rats_youbot.handover.HANDOVER_DEFAULTS is read from this file). Each key
# is rats_core's private ~handover/<key> (lab.launch loads this file into rats_core's namespace, then
# sets ~handover/negotiation from its arg), read at each handover, and overridden by the same key of
# the memory entry handover/config; the table of both is in the package README. The negotiation
# (rats_youbot.negotiation, config/negotiation.yaml) takes its rule, tau, standoff, min_distance,
# reach_margin and max_rounds from here.
handover:
  negotiation: ours           # (rule) ours | thesis: the negotiation's rule (rats_youbot.negotiation)
  insertion: 0.006            # m, the receiver's fingertips past the giver's along its approach. The giver holds the eraser 9 of 12 mm deep (pickup's grasp_depth 0.75; half the height let it squeeze out of Rose's fingers while she drove, lab_sim): 3 mm stick out, and the receiver's fingers, T_tau beside the giver's (never on them), hold 9 mm as well - with their tips 3 mm short of the far face, so a place afterwards does not put them into the table
  step: 0.005                 # m, waypoint spacing of the linear stretches
  rendezvous_min_share: 0.25  # (fraction) of the stand-off: in rendezvous each arm approaches at least this part of it linearly (the shares follow the arms' joint effort, rats_youbot.handover.rendezvous_shares)
  call_timeout: 120.0         # s (wall), one member action
  # where the receiver grasps and how it checks the grasp before the giver opens (issue 17 item 4, rats_youbot.handover_grasp)
  receiver_grasp: aimed       # (rule) aimed = into the middle of the free part of the object the giver's grasp leaves (the object's declared length, the giver's grasp offset), the grasp checked against the object's declared width, a failed check answered by regrasp_attempts more tries with the giver still holding; thesis = T_tau (thesis 6.6: at least half the summed finger widths; tau), holding or not
  finger_width: 0.016         # m, one finger along the tool x (youbot_lab_description.urdf.FINGER_SIZE[0]; a unit test keeps them equal)
  grasp_clearance: 0.002      # m, least gap between the receiver's and the giver's fingers along the object
  grasp_margin: 0.002         # m, least length of the object beyond the receiver's finger edge
  grasp_width_below: 0.005    # m, how much narrower than the object's declared width a close may be: the receivers' good grasps in lab_sim closed 0.7-3.3 mm below the eraser's 18 mm (14.7-17.3 mm: the fingers' contacts give), a finger 4 mm past its end as much - the aim, not this check, keeps the fingers off the end; a finger wholly past it or nothing between them is far below
  grasp_width_above: 0.002    # m, how much wider: none of them closed wider than the declared width
  grasp_finger_tolerance: 0.005  # m, each finger against half the width: the receiver's axis beside the object's mid-plane by up to the open finger's travel beyond it (2.5 mm for the eraser; farther, the open finger meets the object) plus the contacts' give (up to 2.4 mm a finger); the worst good grasp in lab_sim: 3.4 mm (5.6 / 10.7 mm)
  regrasp_attempts: 1         # (count) more closes after a failed check (aimed), each after open + retreat + re-aim
  tau: 0.026                  # m, T_τ: mobile tool point along the fixed arm's tool x axis (one finger width 0.016 m + 0.010 m clear)
  standoff: 0.04              # m, linear approach / retreat along the tool z axes
  min_distance: 0.45          # m, closest xy distance between the two arm bases (table, plate)
  reach_margin: 0.04          # m, both wrists (j4) at least this far inside the stretched arm (a2 + a3) at the pose and along the stand-off stretch. Measured on the lab's geometry (Dummy's arm is the stretched one): at 0 the proposal's 5 mm approach steps are up to 0.09-0.12 rad of Dummy's joints and need 120-152 via points for 4 cm; at 0.04 0.056-0.060 rad and 56-88; beyond, little gain while Dummy's move from candle grows ~0.1 rad/cm
  max_rounds: 10              # (count) negotiation rounds before NEGOTIATION_FAILED (failure class 2)
