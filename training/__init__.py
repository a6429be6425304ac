"""polard's PFADN training pipeline (PyTorch, CPU): network, synthetic data, loss,
training/fine-tuning, export to the engine's model file, evaluation. See docs/training.md."""
