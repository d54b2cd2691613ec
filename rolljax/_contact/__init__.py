"""Two bodies in contact: along a pair of curves (the paper's direction, eqs. 11-17, with arc-length pairing),
and at a point of two surfaces (the contact state, B's pose and the relative curvature)."""
