"""Every numerical tolerance of the test suite, in one place.

Errors are scale-relative unless a name says otherwise: |x − ref| / max(1, |ref|).
Other areas append their constants below under their own heading.
"""

# --- foundation (algebra, quaternion, bridge conversions) -------------------------------
#: round-off level of one exact formula in float64
EXACT = 1e-13
#: cross-checks against Pinocchio on poses, twists, forces (issue 2 acceptance)
PINOCCHIO = 1e-12
#: the transference check: dual part vs a Richardson-extrapolated central difference
FINITE_DIFFERENCE = 1e-8
#: group laws over long products / hypothesis inputs of moderate size
GROUP_LAW = 1e-11
