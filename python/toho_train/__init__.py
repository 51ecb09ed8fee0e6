"""Training for the TOHO networks (docs/TRAINING.md): the procedural data set, the GRAB
converter, the training loops with the paper's losses, the export to toho-weights and the
evaluation. Runs on python3-torch and python3-numpy on the CPU."""
