"""rats_lab: the lab scenario (tidy-up task file and its driver)."""
