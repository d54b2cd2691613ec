"""Trajectories: what every trajectory type offers beyond its fields (quaternions, MuJoCo coordinates, files),
their file formats, and a trajectory turned back into smooth contact curves on both surfaces."""
