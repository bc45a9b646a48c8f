"""Recording, replay and plots for tacframe: every episode as MCAP (JSON messages, JSON schemas)."""
