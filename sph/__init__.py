"""sph: a 1D SPH shock-tube solver fed by kernelsym kernels."""
