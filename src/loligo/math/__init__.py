"""Quaternion and transform kernels (NumPy, vectorised over leading axes)."""
