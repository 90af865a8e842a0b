"""Contact-rich MuJoCo tasks: pivot (one arm, non-prehensile) and box_lift (two arms)."""
