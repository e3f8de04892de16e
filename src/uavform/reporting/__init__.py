"""What a reader sees: the paper's figures for a run, the level comparison report, the
study report, the airframe data sheet and the Tacview replay export."""
