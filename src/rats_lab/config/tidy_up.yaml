# nodes/tidy_up: every ~param the scenario driver reads, default and unit (the declaration:
# rats_lab.ros_io.TIDY_UP_DEFAULTS is read from this file); tools/demo.py and bench/system_test.py
# set them on the command line (rosrun rats_lab tidy_up _variant:=take).
variant: ""                   # (name) give | take | rendezvous; "" = the task file's (give)
timeout: 600.0                # s (wall): bound of the registration wait and of the task
members: hawk,eye,rose,dummy,signal_light   # (ids) that must be registered before the task starts
lab_config: ""                # (path) lab_sim's lab file; "" = lab_sim's config/lab.yaml
report_ground_truth: true     # (bool) read /lab_sim/ground_truth for the report's error columns
report_file: ""               # (path) write the report as JSON there; "" = none
