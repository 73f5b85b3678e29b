"""The pressure systems: the adjoint equation D-G+ (eq. 3) with the delta term (eqs. 11-12,
:mod:`.delta_term`) and Brookshaw's, as sparse matrices (:mod:`.system`), their numba
assembly (:mod:`.assembly`), the operator matrices (:mod:`.matrices`) and the wall rows
(:mod:`.wall_rows`)."""
