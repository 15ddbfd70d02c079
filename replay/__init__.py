"""Reading InK traces back: summaries now; offline re-planning and rerun views build on this."""
