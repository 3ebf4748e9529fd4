"""The tracker: ray-constrained articulated ICP (section 4 of the paper)."""
