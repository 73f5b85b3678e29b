"""SPH on flat arrays: kernels (W, W', sigma), the neighbour search (pair lists), the
operators G+, G-, D-, D+, the Laplacians and the eq. (8) momentum term, and the particle
state. Nothing here knows about pressure systems, schemes or scenes."""
