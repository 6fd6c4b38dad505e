"""numba kernels: plain arrays in, plain arrays out; imports only numpy and numba."""
