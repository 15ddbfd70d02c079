"""Low-level controllers that execute one subgoal (a neighbouring cell) in an environment."""
