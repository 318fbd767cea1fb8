"""Training the learning agents: settings, the loop, checkpoints, logs, shipping a model."""
