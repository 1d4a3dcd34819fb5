"""Training loops and the runtime they share (device, DDP, checkpoints, progress)."""
