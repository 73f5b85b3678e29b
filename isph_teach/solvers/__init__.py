"""Linear solvers with diagnostics (:mod:`.linear`), the compiled CG and BiCGSTAB
(:mod:`.krylov`) and the preconditioners (:mod:`.jacobi`, :mod:`.two_level`). Imports go
one way: jacobi <- two_level <- krylov <- linear."""
