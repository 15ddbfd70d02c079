"""InK: neurosymbolic hierarchical RL with incremental knowledge (docs/architecture.md lists its modules)."""
