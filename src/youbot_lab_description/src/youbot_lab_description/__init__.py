"""The lab's youBots as data: :mod:`youbot_lab_description.geometry` (the checked
``config/youbot_arm.yaml``) and :mod:`youbot_lab_description.urdf` (the URDF generator)."""
