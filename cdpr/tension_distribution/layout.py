"""What the bounded minimum-norm distribution (:mod:`cdpr.tension_distribution.minimum_norm`) and its C twin
(``minimum_norm.c``) share: the codes of an active set, the tolerances and the C function's return
bits, written into ``layout.h`` (:mod:`cdpr.native.layout`)."""
from cdpr.native.layout import Header

FREE, LOWER, UPPER = 0, -1, 1    # a cable of an active set: free, held at its lower or at its upper bound
MAX_ROWS = 3                     # rows of a structure matrix: the degrees of freedom of a planar robot
# slack of the optimality conditions, relative to 1 + the largest bounds: rounding, not a modelling choice
TOLERANCE = 1e-12
# a Gram matrix of the free columns whose determinant is below this fraction of trace^rows is singular:
# those cables cannot produce every wrench
DEGENERATE = 1e-12
# the dual ascent that finds the active set: its Newton steps, and the halvings of a step that does not
# raise the dual; past either the active sets are searched one by one
ASCENT_STEPS, ASCENT_HALVINGS = 30, 30
SATURATED, HINTED = 1, 2         # bits of the C function's result: no bounded forces give w; the hint held

HEADER = Header(
    prefix="CDPR_TENSION_DISTRIBUTION",
    summary="""The bounded minimum-norm distribution of cdpr/tension_distribution/minimum_norm.py on typed
doubles (minimum_norm.c): forces f with A f = w within [lo, hi], ||f|| least, for a structure matrix A of
`rows` rows (1 to MAX_ROWS) and n columns, passed row after row. An active set holds a code per cable
(FREE, LOWER, UPPER); `sets` are the n_sets active sets of active_sets(n, rows), row after row.""",
    constants={"FREE": FREE, "LOWER": LOWER, "UPPER": UPPER, "MAX_ROWS": MAX_ROWS, "TOLERANCE": TOLERANCE,
               "DEGENERATE": DEGENERATE, "ASCENT_STEPS": ASCENT_STEPS, "ASCENT_HALVINGS": ASCENT_HALVINGS,
               "SATURATED": SATURATED, "HINTED": HINTED},
    layouts={})
