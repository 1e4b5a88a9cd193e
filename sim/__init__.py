"""PyBullet worlds and robot skills (the only package that imports pybullet)."""
