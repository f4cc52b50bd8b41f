"""Typed config schemas (Hydra ConfigStore) and the range checks every run starts with."""
